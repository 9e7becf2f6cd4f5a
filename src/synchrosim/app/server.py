"""Start and stop the explorer's Streamlit server (``synchrosim serve``; the browser tests use it too).

The server runs in a subprocess (``python -m streamlit run app/main.py``),
bound to 127.0.0.1 unless told otherwise, headless, with usage statistics,
the file watcher and the e-mail prompt off. Nothing here imports Streamlit.
"""

from __future__ import annotations

import importlib.util
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

from ..errors import InputError
from . import APP_SCRIPT

__all__ = ["DEFAULT_ADDRESS", "DEFAULT_PORT", "streamlit_command", "port_in_use", "free_port", "start",
           "wait_until_ready", "stop", "serve"]

DEFAULT_ADDRESS = "127.0.0.1"
DEFAULT_PORT = 8501
#: Largest upload the server accepts at all [MB]. The pages bound each kind of file further (1 MB for a
#: parameter file, 8 MB for a rig record) and say so on the page; only a file past this bound is refused
#: by the browser itself.
MAX_UPLOAD_MB = 64


def streamlit_command(port: int = DEFAULT_PORT, address: str = DEFAULT_ADDRESS) -> list:
    """The command line that runs the explorer."""
    return [sys.executable, "-m", "streamlit", "run", str(APP_SCRIPT),
            "--server.address", address, "--server.port", str(int(port)),
            "--server.headless", "true", "--browser.gatherUsageStats", "false",
            "--server.showEmailPrompt", "false", "--server.fileWatcherType", "none",
            "--server.runOnSave", "false", "--server.maxUploadSize", str(MAX_UPLOAD_MB),
            "--client.toolbarMode", "minimal", "--global.developmentMode", "false"]


def port_in_use(port: int, address: str = DEFAULT_ADDRESS) -> bool:
    """True if a server already listens on (address, port)."""
    family = socket.AF_INET6 if ":" in address else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server will
        try:
            s.bind((address, int(port)))
        except OSError:
            return True
    return False


def free_port(address: str = DEFAULT_ADDRESS) -> int:
    """A port that is free on ``address`` now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((address, 0))
        return s.getsockname()[1]


def _check(port, address) -> None:
    if not isinstance(port, int) or isinstance(port, bool) or not 1 <= port <= 65535:
        raise InputError(f"port = {port!r} is outside the allowed range [1, 65535]")
    if importlib.util.find_spec("streamlit") is None:
        raise InputError("the explorer needs streamlit: pip install 'streamlit==1.68.0'")
    if port_in_use(port, address):
        raise InputError(f"port {port} on {address} is in use: stop the program that uses it, or choose another "
                         f"port with --port")


def start(port: int = DEFAULT_PORT, address: str = DEFAULT_ADDRESS, params=None, *, log=None,
          env=None) -> subprocess.Popen:
    """Start the server in a subprocess and return it (not yet ready: see :func:`wait_until_ready`).

    ``params`` (a built-in set name or a TOML file) is the parameter set the
    explorer starts with; ``log`` is a file object for the server's output
    (default: this process's stdout and stderr).
    """
    _check(port, address)
    child_env = dict(os.environ if env is None else env)
    if params is not None:
        from ..params import builtin_sets, load_params

        load_params(params)  # a clear error now rather than a fallback in the page
        source = str(params)
        if source not in builtin_sets():
            source = str(Path(source).resolve())
        child_env["SYNCHROSIM_APP_PARAMS"] = source
    child_env.setdefault("PYTHONUNBUFFERED", "1")
    kwargs = {}
    if log is not None:
        kwargs = {"stdout": log, "stderr": subprocess.STDOUT}
    return subprocess.Popen(streamlit_command(port, address), env=child_env, stdin=subprocess.DEVNULL,
                            start_new_session=True, **kwargs)


def wait_until_ready(proc: subprocess.Popen, port: int, address: str = DEFAULT_ADDRESS,
                     timeout: float = 60.0) -> str:
    """Wait for the health endpoint; return the app's URL. Raises RuntimeError if the server dies or hangs."""
    host = f"[{address}]" if ":" in address else address
    url = f"http://{host}:{port}"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"the explorer's server exited with code {proc.returncode} before it was ready")
        try:
            with urllib.request.urlopen(f"{url}/_stcore/health", timeout=2) as r:
                if r.status == 200:
                    return url
        except (urllib.error.URLError, OSError):
            pass
        time.sleep(0.25)
    raise RuntimeError(f"the explorer's server did not answer on {url} within {timeout:g} s")


def stop(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """Stop the server started by :func:`start` (its own process group), by its id."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, 15)
    except ProcessLookupError:
        return
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, 9)
        proc.wait(timeout)


def serve(port: int = DEFAULT_PORT, address: str = DEFAULT_ADDRESS, params=None) -> int:
    """Run the explorer until Ctrl-C; the ``synchrosim serve`` command."""
    if address not in ("127.0.0.1", "localhost", "::1"):
        print(f"synchrosim: warning: serving on {address}: other machines may reach the explorer",
              file=sys.stderr)
    proc = start(port, address, params)

    def _terminate(signum, frame):  # `kill` of synchrosim stops the server too
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        url = wait_until_ready(proc, port, address)
        print(f"synchrosim explorer: {url}  (Ctrl-C stops it)", flush=True)
        return proc.wait()
    except KeyboardInterrupt:
        return 0
    except RuntimeError as e:
        print(f"synchrosim: error: {e}", file=sys.stderr)
        return 1
    finally:
        stop(proc)
        signal.signal(signal.SIGTERM, previous)
