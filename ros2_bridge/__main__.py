from ros2_bridge.host import main

raise SystemExit(main())
