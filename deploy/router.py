"""``lagr router``: the robot's Zenoh router as a Python session in router mode.

It listens on tcp/127.0.0.1:7447 unless told otherwise and stays up until
SIGINT/SIGTERM. It is a host like the others (liveliness token, status), so a
supervisor sees it. The same JSON5 (``deploy/zenoh/router.json5``) also runs
the official ``zenohd``.
"""

from __future__ import annotations

from collections.abc import Sequence

from deploy.configs import config_for
from lagr.hosting.host import Host
from lagr.hosting.session import SessionOptions, build_config_dict


class Router(Host):
    """Zenoh router for the robot's hosts (multicast scouting off)."""

    name = "router"
    default_mode = "router"

    def start(self) -> None:
        super().start()
        config = build_config_dict(SessionOptions.from_args(self.args), self.default_mode)
        # One line on stdout that launchers and tests wait for.
        print(f"lagr router: listening on {', '.join(config['listen']['endpoints'])}", flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    parser = Router.build_parser()
    parser.prog = "lagr router"
    parser.set_defaults(mode="router", zenoh_config=str(config_for("router")))
    args = parser.parse_args(argv)
    from lagr.hosting.host import configure_logging, run_host

    configure_logging(args.log_level)
    return run_host(Router(args))


if __name__ == "__main__":
    raise SystemExit(main())
