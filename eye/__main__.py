from eye.host import main

raise SystemExit(main())
