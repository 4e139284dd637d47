from sim_bridge.host import main

raise SystemExit(main())
