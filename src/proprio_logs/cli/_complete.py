"""Shell completion of values (``--install-completion`` sets it up): profile names and files."""

from __future__ import annotations

import os

from proprio_logs.api import available_profiles


def complete_profile(incomplete: str) -> list[str]:
    """``--profile`` completes to the shipped profiles' names and to the ``.toml`` files (and
    folders, to descend into) of the path typed so far."""
    names = [n for n in available_profiles() if n.startswith(incomplete)]
    folder, stem = os.path.split(incomplete)
    try:
        entries = sorted(os.scandir(folder or "."), key=lambda e: e.name)
    except OSError:
        return names
    files = [
        os.path.join(folder, e.name) + ("/" if e.is_dir() else "")
        for e in entries
        if e.name.startswith(stem)
        and (not e.name.startswith(".") or stem.startswith("."))
        and (e.is_dir() or e.name.endswith(".toml"))
    ]
    return names + files
