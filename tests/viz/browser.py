"""Headless Chromium screenshots of local HTML files, for the browser tests.

The flags are the ones measured in ``DESIGN.md``: no sandbox, no GPU, no network side traffic
(QUIC, component updates, sync, background networking) and a fresh profile per call, so a run
neither reads nor leaves any browser state.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

#: Where Debian's ``chromium`` package puts the browser, if it is not on ``PATH``.
DEBIAN_CHROMIUM = Path("/usr/bin/chromium")


class ChromiumNotFound(RuntimeError):
    """No Chromium executable was found."""


def find_chromium() -> Path | None:
    """The Chromium executable (``chromium`` on ``PATH``, else ``/usr/bin/chromium``), or None."""
    found = shutil.which("chromium")
    if found:
        return Path(found)
    if DEBIAN_CHROMIUM.is_file() and os.access(DEBIAN_CHROMIUM, os.X_OK):
        return DEBIAN_CHROMIUM
    return None


def _kill_group(process: subprocess.Popen) -> None:
    """Kill the process group of ``process`` (started with its own session), if still alive."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    process.wait()


def chromium_screenshot(
    html_path: str | Path,
    png_path: str | Path,
    *,
    width: int,
    height: int,
    budget_ms: int,
    timeout_s: float = 120.0,
) -> Path:
    """Render ``html_path`` in headless Chromium and save a ``width`` x ``height`` PNG.

    ``budget_ms`` is Chromium's ``--timeout``: the wall-clock time the page gets to load and
    run its scripts before the shot at the latest. (``--virtual-time-budget`` hung Chromium 156
    on Meshcat's animated replay page in 5 of 10 runs here, writing no PNG; ``--timeout`` took
    the same screenshot in 8 of 8, in about 2 s.) Raises :class:`ChromiumNotFound` if there is no
    Chromium, and :class:`RuntimeError` (with Chromium's output) if it fails, times out after
    ``timeout_s`` wall-clock seconds, or writes no PNG.
    """
    chromium = find_chromium()
    if chromium is None:
        raise ChromiumNotFound(
            "headless Chromium not found: neither `chromium` on PATH nor "
            f"{DEBIAN_CHROMIUM} (Debian: apt-get install chromium)"
        )
    html_path = Path(html_path).resolve()
    png_path = Path(png_path).resolve()
    png_path.parent.mkdir(parents=True, exist_ok=True)
    png_path.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(
        prefix="pushviz-chromium-", ignore_cleanup_errors=True
    ) as profile:
        command = [
            str(chromium),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            f"--screenshot={png_path}",
            f"--window-size={width},{height}",
            f"--timeout={budget_ms}",
            html_path.as_uri(),
        ]
        # Chromium forks helper processes that can outlive it and keep pipes open: give it a
        # log file instead of pipes and its own process group, killed as a whole on timeout.
        log_path = Path(profile) / "chromium.log"
        with open(log_path, "w+", encoding="utf-8", errors="replace") as log:
            process = subprocess.Popen(
                command,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            try:
                returncode = process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                _kill_group(process)
                log.seek(0)
                raise RuntimeError(
                    f"chromium did not finish within {timeout_s:g} s on {html_path}:\n"
                    f"{log.read()[-4000:]}"
                ) from None
            finally:
                _kill_group(process)
            log.seek(0)
            output = log.read()
    if returncode != 0 or not png_path.is_file():
        raise RuntimeError(
            f"chromium failed (exit {returncode}, screenshot "
            f"{'written' if png_path.is_file() else 'missing'}) on {html_path}:\n"
            f"{output[-4000:]}"
        )
    return png_path
