"""Debian's Chromium driven by Playwright's Python package (never a downloaded browser build).

The flags keep Chromium off the network (this machine has none) and headless as root.
"""

from __future__ import annotations

from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
]
