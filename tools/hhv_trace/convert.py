# `hhv-trace convert IN OUT`: copies a CAN log between python-can's formats, chosen by extension;
# frames python-can cannot parse are counted (as in every other subcommand) and left out.
from __future__ import annotations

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
    except ValueError as exc:
        raise TraceError(f"{dst}: python-can cannot write this format ({exc}); use one of "
                         f".asc .blf .csv .log .trc .mf4 .db (optionally .gz)")
    except OSError as exc:
        raise TraceError(f"{dst}: cannot create it ({exc.strerror}); check the folder exists")
    n = 0
    with writer:
        writer.on_message_received(first)
        n = 1
        for msg in messages:
            writer.on_message_received(msg)
            n += 1
    return n, problems
