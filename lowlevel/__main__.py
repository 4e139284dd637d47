from lowlevel.host import main

raise SystemExit(main())
