from lagr.hosting.thread_pools import settle_thread_pools

settle_thread_pools()  # before numpy and OpenCV load

from sim_bridge.host import main  # noqa: E402

raise SystemExit(main())
