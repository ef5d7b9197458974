"""A MATLAB/Octave model: ``--model tau.m``, a function file ``function tau = tau(q, qd, qdd)`` run by GNU Octave.

The function takes the joint positions [rad or m], velocities and accelerations and returns
the torques [N m or N], in Pinocchio's joint order. It may be written per state (column
vectors of nv, returning nv numbers) or vectorised over rows (N x nv matrices, returning N x nv).

One Octave session (``octave --no-gui --quiet --norc --no-history``, Debian's ``octave``) is
started for the model, on its first evaluation, and runs :file:`octave_driver.m`: each batch
of states the harness asks for is written to a private temporary folder (float64, exact), the
function is called ONCE on the whole batch, and the torques are read back. Whether the
function is vectorised is found on the first batch, inside Octave: the batch is tried, and
checked against one-row calls on its first, middle and last states; when it fails or
disagrees, Octave loops over the states itself. Nothing is called per state from Python.

What the function prints goes to stderr (never into ``--json``). Errors, each one line and exit
2: Octave not installed (``apt-get install octave``), a file that is missing, not a function
file (a script) or not valid Octave (Octave's parse error, on one line), a function of fewer
than 3 arguments; an error inside the function or a wrong size is a model error naming the
state. Octave's start and each call are bounded by :data:`START_TIMEOUT` and
:data:`CALL_TIMEOUT` (plus :data:`TIMEOUT_PER_STATE` per state).
"""

from __future__ import annotations

import os
import re
import select
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import weakref
from pathlib import Path
from typing import IO, Any

import numpy as np

from ..exceptions import SpacearmError
from .models import DynamicsModel, ModelError

#: Seconds Octave may take to start and load the function.
START_TIMEOUT = 60.0
#: Seconds one call on a batch may take, plus :data:`TIMEOUT_PER_STATE` per state.
CALL_TIMEOUT = 120.0
TIMEOUT_PER_STATE = 0.01
#: The Octave command (Debian's package ``octave``).
OCTAVE = "octave"
OCTAVE_FLAGS = ("--no-gui", "--quiet", "--norc", "--no-history")
#: Function names Octave can call: a letter, then letters, digits, underscores.
_IDENTIFIER = re.compile(r"[A-Za-z]\w*\Z", re.ASCII)


class OctaveModelError(SpacearmError):
    """A ``.m`` model that cannot be run: Octave missing, a bad file, Octave failing to start.

    Attributes:
        path: the ``.m`` file.
        reason: what is wrong, and how to fix it.
    """

    def __init__(self, path: str, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"--model {path}: {reason}")


def _forward(stream: IO[bytes]) -> None:
    """Copy Octave's output (the function's prints, Octave's warnings) to our stderr."""
    for line in iter(stream.readline, b""):
        sys.stderr.write(line.decode("utf-8", "replace"))
        sys.stderr.flush()


def _stop(process: subprocess.Popen[bytes], reply: int, work: str) -> None:
    """End the Octave session, close its pipe, remove the temporary folder (also at exit)."""
    if process.poll() is None:
        try:
            Path(work, "request.tmp").write_text("quit")
            os.replace(Path(work, "request.tmp"), Path(work, "request"))
            process.wait(timeout=2.0)
        except (OSError, subprocess.TimeoutExpired):
            process.kill()
            process.wait()
    os.close(reply)
    shutil.rmtree(work, ignore_errors=True)


class _Session:
    """One running Octave with the driver; requests are files, replies lines on a pipe."""

    def __init__(self, path: Path, name: str, nv: int, shown: str):
        self.shown, self.nv = shown, nv
        self.work = tempfile.mkdtemp(prefix="spacearm-octave-")
        read, write = os.pipe()
        env = {
            **os.environ,
            "SPACEARM_FN": name,
            "SPACEARM_DIR": str(path.parent),
            "SPACEARM_NV": str(nv),
            "SPACEARM_WORK": self.work,
            "SPACEARM_REPLY": f"/dev/fd/{write}",
        }
        driver = Path(__file__).with_name("octave_driver.m")
        try:
            self.process = subprocess.Popen(
                [OCTAVE, *OCTAVE_FLAGS, str(driver)],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                pass_fds=(write,),
                env=env,
            )
        except OSError as exc:
            os.close(read)
            shutil.rmtree(self.work, ignore_errors=True)
            raise OctaveModelError(shown, f"cannot start {OCTAVE} ({exc.strerror or exc})") from None
        finally:
            os.close(write)
        self.reply = read
        self._buffer = bytearray()
        assert self.process.stdout is not None
        threading.Thread(target=_forward, args=(self.process.stdout,), daemon=True).start()
        self._finalizer = weakref.finalize(self, _stop, self.process, read, self.work)

    def close(self) -> None:
        """End Octave and remove the temporary folder."""
        self._finalizer()

    def answer(self, timeout: float, doing: str) -> str:
        """The driver's next non-empty reply line (heartbeats skipped)."""
        deadline = time.monotonic() + timeout
        while True:
            if b"\n" in self._buffer:
                end = self._buffer.index(b"\n")
                line = bytes(self._buffer[:end])
                del self._buffer[: end + 1]
                if line.strip():
                    return line.decode("utf-8", "replace").strip()
                continue
            self._read(deadline, timeout, doing)

    def take(self, size: int, timeout: float, doing: str) -> bytes:
        """The next ``size`` bytes of the reply pipe (the torques after "ok")."""
        deadline = time.monotonic() + timeout
        while len(self._buffer) < size:
            self._read(deadline, timeout, doing)
        out = bytes(self._buffer[:size])
        del self._buffer[:size]
        return out

    def _read(self, deadline: float, timeout: float, doing: str) -> None:
        """Wait for more of the reply pipe, until ``deadline``."""
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                self.close()
                raise OctaveModelError(self.shown, f"Octave gave no answer within {timeout:g} s while {doing}")
            ready, _, _ = select.select([self.reply], [], [], min(left, 1.0))
            if ready:
                chunk = os.read(self.reply, 65536)
                if not chunk:
                    code = self.process.wait()
                    self.close()
                    raise OctaveModelError(self.shown, f"Octave ended (exit status {code}) while {doing}")
                self._buffer += chunk
                return

    def evaluate(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray | None, str]:
        """``(tau (N, nv), mode)`` or ``(None, the error)`` for one batch."""
        n = q.shape[0]
        np.concatenate([q, qd, qdd], axis=1).astype("<f8").tofile(os.path.join(self.work, "states.bin"))
        Path(self.work, "request.tmp").write_text(str(n))
        os.replace(Path(self.work, "request.tmp"), Path(self.work, "request"))
        timeout = CALL_TIMEOUT + TIMEOUT_PER_STATE * n
        doing = f"running the function on {n} states"
        line = self.answer(timeout, doing)
        status, _, rest = line.partition(" ")
        if status != "ok":
            return None, rest
        out = np.frombuffer(self.take(8 * n * self.nv, timeout, doing), dtype="<f8")
        return out.reshape(n, self.nv).copy(), rest


class OctaveModel(DynamicsModel):
    """The harness's view of ``--model tau.m`` (see the module docstring).

    Args:
        path: the ``.m`` function file.
        nv: number of degrees of freedom.

    Attributes:
        mode: ``"batch"`` (vectorised over rows) or ``"loop"`` (per state, looped in Octave), once
            the first batch has run; ``None`` before.
        calls: how many batches Octave has run.

    Raises:
        OctaveModelError: Octave missing, the file missing or its name not a valid function name
            (checked here); a script, a parse error, too few arguments (at the first evaluation,
            or :meth:`start`).
    """

    def __init__(self, path: str, nv: int):
        file = Path(path)
        if shutil.which(OCTAVE) is None:
            raise OctaveModelError(
                path, f"GNU Octave is not installed ({OCTAVE} not found on PATH): apt-get install octave"
            )
        if not file.is_file():
            raise OctaveModelError(path, "file not found" if not file.exists() else "is not a file")
        if not _IDENTIFIER.match(file.stem):
            raise OctaveModelError(
                path, f"{file.name}: Octave calls a function by its file name, and {file.stem!r} is not a valid "
                "name (letters, digits and _, starting with a letter): rename the file"
            )  # fmt: skip
        self._file = file.resolve()
        self._session: _Session | None = None
        self.mode: str | None = None
        self.calls = 0
        super().__init__(path, nv, tau_batch=self._evaluate)

    def start(self) -> None:
        """Start Octave and load the function (done by the first evaluation otherwise).

        Raises:
            OctaveModelError: see the class docstring.
        """
        if self._session is not None:
            return
        session = _Session(self._file, self._file.stem, self.nv, self.name)
        line = session.answer(START_TIMEOUT, f"starting and loading {self._file.name}")
        status, _, rest = line.partition(" ")
        if status != "ready":
            session.close()
            raise OctaveModelError(self.name, rest or line)
        self._session = session

    def close(self) -> None:
        """End the Octave session (it also ends with the model or the process)."""
        if self._session is not None:
            self._session.close()
            self._session = None

    def _evaluate(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> Any:
        try:
            self.start()
            assert self._session is not None
            out, detail = self._session.evaluate(q, qd, qdd)
        except OctaveModelError as exc:  # a timeout, Octave ending: a model error like any other
            self._session = None
            raise ModelError(self.name, exc.reason) from None
        self.calls += 1
        if out is None:
            raise ModelError(self.name, f"Octave: {detail}")
        self.mode = detail
        return out
