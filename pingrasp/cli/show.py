"""``pingrasp show RESULT``: a saved result's summary, HTML scene or figure."""

from __future__ import annotations

from pathlib import Path

from .common import EXIT_OK, exporters, load_result
from .format import format_summary


def run(args) -> int:
    exports = exporters(args.html, args.png)
    result = load_result(args.result)
    if not exports:
        name = (result.info or {}).get("scenario", {}).get("name") or Path(args.result).stem
        print(format_summary(result, name))
        return EXIT_OK
    for export, path, what in exports:
        written = export(result, path, hand=None)
        print(f"wrote {written or path} ({what})")
    return EXIT_OK
