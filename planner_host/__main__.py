from planner_host.host import main

raise SystemExit(main())
