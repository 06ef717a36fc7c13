# `hhv-trace convert IN OUT`: copies a CAN log between python-can's formats, chosen by extension;
# frames python-can cannot parse are counted (as in every other subcommand) and left out.
from __future__ import annotations

import queue
import time
from pathlib import Path

import can

from hhv_trace.errors import TraceError
from hhv_trace.reader import ReadProblems, read_messages


def convert(src: Path, dst: Path, progress: bool = True) -> tuple:
    """Reads `src`, writes `dst` with can.Logger. Returns (frames written, ReadProblems);
    raises TraceError if either side is unusable."""
    problems = ReadProblems()
    messages = read_messages(Path(src), problems, progress=progress)
    first = next(messages, None)  # opens and checks the input before the output is created
    if first is None:
        raise TraceError(f"{src}: no CAN frames could be read from it; nothing to convert")
    try:
        writer = can.Logger(str(dst))
    except OSError as exc:
        raise TraceError(f"{dst}: cannot create it ({exc.strerror}); check the folder exists")
    except Exception as exc:  # unknown suffix (ValueError), missing optional package (mf4), ...
        raise TraceError(f"{dst}: python-can cannot write this format ({exc}); use one of "
                         f".asc .blf .csv .log .trc .db (optionally .gz)")
    n = 0
    try:
        writer.on_message_received(first)
        n = 1
        for msg in messages:
            writer.on_message_received(msg)
            n += 1
    except (OSError, ValueError, TypeError) as exc:
        raise TraceError(f"{dst}: writing frame {n + 1} failed ({exc}); check the disk and the format")
    finally:
        close_writer(writer)
    return n, problems


def close_writer(writer) -> None:
    """Stops a python-can writer after its background queue is drained: python-can 4.4's
    SqliteWriter drops what is still queued when stop() comes during a backlog."""
    buffer = getattr(writer, "buffer", None)
    if isinstance(buffer, (queue.Queue, queue.SimpleQueue)):
        deadline = time.monotonic() + 600.0
        while not buffer.empty() and time.monotonic() < deadline:
            time.sleep(0.01)
    writer.stop()
