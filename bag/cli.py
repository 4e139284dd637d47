"""``lagr bag``: inspect and repair recordings (info, recover, export-can, add-view)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="lagr bag", description="Inspect and repair MCAP recordings.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    info = sub.add_parser("info", help="keys, types, counts, rates and duration of a recording")
    info.add_argument("file", type=Path)
    rec = sub.add_parser("recover", help="rebuild summary and index of a truncated recording into a new file")
    rec.add_argument("file", type=Path)
    rec.add_argument("output", type=Path, nargs="?", help="output file (default FILE.recovered.mcap)")
    exp = sub.add_parser("export-can", help="write the recorded CAN frames as .asc or .blf (python-can)")
    exp.add_argument("file", type=Path)
    exp.add_argument("output", type=Path, help="OUT.asc or OUT.blf")
    view = sub.add_parser("add-view", help="copy a recording with the viewer topics added (cameras as Images, "
                          "the trajectory) for Foxglove and deploy/foxglove/lagr.json")
    view.add_argument("file", type=Path)
    view.add_argument("output", type=Path, nargs="?", help="output file (default FILE.view.mcap)")
    view.add_argument("--ns", default=None, help="key namespace of the recording (default lagr)")
    args = p.parse_args(argv)
    if not args.file.is_file():
        p.exit(2, f"lagr bag {args.command}: error: {args.file}: no such file\n")
    try:
        if args.command == "info":
            from bag.info import bag_info, format_info

            print(format_info(bag_info(args.file)))
        elif args.command == "recover":
            from bag.recover import recover

            output = args.output or args.file.with_suffix(".recovered.mcap")
            count, truncated = recover(args.file, output)
            print(f"{output}: {count} messages, summary and index written"
                  + (f" ({args.file} broke off mid-record; everything before it is kept)" if truncated else ""))
        elif args.command == "add-view":
            from bag.add_view import add_view

            output = args.output or args.file.with_suffix(".view.mcap")
            copied, added = add_view(args.file, output, args.ns)
            print(f"{output}: {copied} messages copied, {added} viewer messages added")
        else:
            from bag.export_can import export_can

            count = export_can(args.file, args.output)
            print(f"{args.output}: {count} CAN frames")
    except ValueError as exc:  # NotMcap among them
        p.exit(2, f"lagr bag {args.command}: error: {exc}\n")
    except Exception as exc:  # a file that is not MCAP at all, or broken beyond reading
        p.exit(1, f"lagr bag {args.command}: error: {args.file}: cannot read it as MCAP: {exc}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
