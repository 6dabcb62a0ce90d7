"""Data at rest readable by the service account only: the data directory 0700, its files 0600.

The data directory holds the SQLite database and its WAL/SHM (token hashes, LTI state, launch
data), the dev secret key and the generated LTI signing keys. Files are created private
explicitly (``os.open(..., 0o600)``, ``mkdir`` then ``chmod 0o700``: ``mkdir``'s mode is masked
by the umask), so the result does not depend on the umask the process inherited. SQLite creates
``-wal``/``-shm``/``-journal`` with the database file's own mode, so a private database file
keeps them private too.

A directory left too open by an earlier version or by hand is tightened on start, with a
warning, when it is ours to tighten: owned by this user and not a shared directory (sticky bit,
as ``/tmp``). Otherwise it is only reported.
"""

from __future__ import annotations

import logging
import os
import stat
from pathlib import Path

DIR_MODE = 0o700
FILE_MODE = 0o600
OPEN_BITS = stat.S_IRWXG | stat.S_IRWXO  # anything for group or others

log = logging.getLogger("shiplab.files")


def _is_ours(path: Path, info: os.stat_result) -> bool:
    return info.st_uid == os.getuid() and not info.st_mode & stat.S_ISVTX


def ensure_private_dir(path: Path) -> Path:
    """Create ``path`` (and missing parents) if needed; leave it 0700 with its files 0600."""
    path = Path(path)
    if not path.exists():
        path.mkdir(parents=True, exist_ok=True)
        os.chmod(path, DIR_MODE)  # parents keep the default: they may be shared
        return path
    info = path.stat()
    if not info.st_mode & OPEN_BITS:
        tighten_files(path)
        return path
    if not _is_ours(path, info):
        log.warning("data directory %s is mode %o and not ours to change; make it 0700",
                    path, stat.S_IMODE(info.st_mode))
        return path
    log.warning("data directory %s was mode %o; tightened to 0700",
                path, stat.S_IMODE(info.st_mode))
    os.chmod(path, DIR_MODE)
    tighten_files(path)
    return path


def tighten_files(directory: Path) -> None:
    """Every regular file of ours directly in ``directory``: no permission for group/others
    (0644 → 0600)."""
    for entry in os.scandir(directory):
        try:
            info = entry.stat(follow_symlinks=False)
        except FileNotFoundError:  # a WAL checkpoint or temp file that just went away
            continue
        if stat.S_ISREG(info.st_mode) and info.st_mode & OPEN_BITS and _is_ours(Path(entry), info):
            mode = stat.S_IMODE(info.st_mode)
            private = mode & ~OPEN_BITS  # the owner's bits stay (an executable stays one)
            log.warning("%s was mode %o; tightened to %o", entry.path, mode, private)
            os.chmod(entry.path, private)


def create_private_file(path: Path) -> None:
    """Create ``path`` empty and 0600 unless it exists (then only tighten it if too open)."""
    try:
        os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, FILE_MODE))
        os.chmod(path, FILE_MODE)  # O_CREAT's mode is masked by the umask too
    except FileExistsError:
        info = os.stat(path)
        if info.st_mode & OPEN_BITS and _is_ours(Path(path), info):
            os.chmod(path, FILE_MODE)


def open_private(path: Path, flags: int = os.O_RDWR | os.O_CREAT) -> int:
    """``os.open`` for a file that must be created 0600 (a lock file, a temporary file)."""
    fd = os.open(path, flags, FILE_MODE)
    info = os.fstat(fd)
    if info.st_mode & OPEN_BITS and _is_ours(Path(path), info):
        os.fchmod(fd, FILE_MODE)  # an existing lock file from before this policy
    return fd
