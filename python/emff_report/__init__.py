"""emff_report: figures (PNG + SVG) and a Markdown/HTML report from the data folder `emff reproduce` writes.

Usage: PYTHONPATH=python /usr/bin/python3 -m emff_report OUT [--quiet]
Exit codes: 0 success; 2 bad input (a missing file, malformed JSON or CSV, a summary.json that does not follow
summary.schema.json), named. Uses Debian's python3-numpy, python3-matplotlib and python3-jsonschema.
What to draw comes from summary.json alone: its figures[] list, and the section of every comparison.
"""
from .inputs import InputError
from .report import render

__all__ = ["InputError", "render", "main"]


def main(argv=None):
    import argparse
    import sys

    parser = argparse.ArgumentParser(
        prog="python3 -m emff_report",
        description="Render emff's data folder (written by `emff reproduce`) into OUT/figures/*.png|svg, "
                    "OUT/report.md and OUT/report.html.")
    parser.add_argument("out", metavar="OUT", help="data folder, e.g. out/paper")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")
    parser.add_argument("--jobs", type=int, default=None,
                        help="processes drawing the figures (default: the cores available, or EMFF_REPORT_JOBS)")
    args = parser.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs {args.jobs}: give 1 or more")
    try:
        render(args.out, log=(lambda *_: None) if args.quiet else print, jobs=args.jobs)
    except InputError as e:
        print(f"emff_report: error: {e}", file=sys.stderr)
        return 2
    return 0
