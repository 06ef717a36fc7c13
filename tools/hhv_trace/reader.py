# Reads any CAN log python-can reads (by extension), frame by frame, and survives broken lines:
# a line a reader chokes on is counted with its number and reading resumes after it.
"""Fault-tolerant iteration over python-can's log readers.

python-can does the parsing (can.io's ASCReader, BLFReader, CSVReader, CanutilsLogReader,
MF4Reader, SqliteReader, TRCReader and plug-ins; .gz of any of them through can.LogReader).
When a text reader raises on a line, the generator dies; this module records the line and
starts a fresh reader of the same class, with the same header state, on the same open file, so
reading goes on with the next line. Binary formats stop at the first corrupt object (counted).
python-can's own warnings (e.g. TRCReader's "Failed to parse") are counted, not printed.
"""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, List, Optional

import can
from can.io.generic import TextIOMessageReader

from hhv_trace.errors import TraceError
from hhv_trace.progress import Progress

try:  # the suffix -> reader map python-can's LogReader dispatches on
    from can.io.player import MESSAGE_READERS as _READERS
except ImportError:  # pragma: no cover - older python-can
    _READERS = {".asc": can.ASCReader, ".blf": can.BLFReader, ".csv": can.CSVReader,
                ".log": can.CanutilsLogReader, ".trc": can.TRCReader}

MAX_EXAMPLES = 5


@dataclass
class ReadProblems:
    """What went wrong while reading: counts and the first few examples (line, text, error)."""

    malformed_lines: int = 0
    reader_warnings: int = 0
    truncated: bool = False
    examples: List[str] = field(default_factory=list)

    def note(self, text: str) -> None:
        if len(self.examples) < MAX_EXAMPLES:
            self.examples.append(text)


class _LineCountingFile:
    """A text file wrapper that counts lines and characters and can push a line back."""

    def __init__(self, f) -> None:
        self._f = f
        self.line_no = 0
        self.chars = 0
        self.last_line = ""
        self._pushed: List[str] = []

    def __iter__(self):
        return self

    def __next__(self) -> str:
        if self._pushed:
            return self._pushed.pop()
        line = next(self._f)
        self.line_no += 1
        self.chars += len(line)
        self.last_line = line
        return line

    def readline(self, *args) -> str:
        try:
            return self.__next__()
        except StopIteration:
            return ""

    def push_back(self, line: str) -> None:
        self._pushed.append(line)

    def __getattr__(self, name):
        return getattr(self._f, name)


class _CountingHandler(logging.Handler):
    def __init__(self, problems: ReadProblems) -> None:
        super().__init__(logging.WARNING)
        self.problems = problems

    def emit(self, record: logging.LogRecord) -> None:
        self.problems.reader_warnings += 1
        self.problems.note(f"python-can: {record.getMessage()}"[:160])


def supported_suffixes() -> List[str]:
    """The log suffixes python-can can read here (plus .gz of the text ones)."""
    return sorted(_READERS)


def check_readable(path: Path) -> None:
    """Raises TraceError (one line) if `path` is missing, a directory or of unknown format."""
    if not path.exists():
        raise TraceError(f"{path}: no such file; give the path of a CAN log")
    if path.is_dir():
        raise TraceError(f"{path}: is a directory; give the path of a CAN log file in it")
    if not os.access(path, os.R_OK):
        raise TraceError(f"{path}: not readable (permissions); check the file's mode")
    suffix = path.suffix.lower()
    if suffix != ".gz" and suffix not in _READERS:
        raise TraceError(f"{path}: unknown log format '{suffix}'; python-can reads "
                         f"{', '.join(supported_suffixes())} (and .gz of them)")


def _resume(reader):
    """A fresh reader of the same class and state on the same open file, header already read."""
    fresh = object.__new__(type(reader))
    fresh.__dict__.update(reader.__dict__)
    if hasattr(fresh, "_extract_header"):
        fresh._extract_header = lambda: None  # ASC / TRC: header state is copied, not re-read
    if isinstance(reader, can.CSVReader):
        fresh.file.push_back("header\n")       # CSVReader skips one header line in __iter__
    return fresh


def read_messages(path: Path, problems: ReadProblems, progress: bool = True) -> Iterator[can.Message]:
    """Yields every can.Message of the log at `path`; counts broken lines into `problems`.
    Raises TraceError if the file cannot be opened as its format at all."""
    path = Path(path)
    check_readable(path)
    suffix = path.suffix.lower()
    total = path.stat().st_size
    can_logger = logging.getLogger("can")
    handler = _CountingHandler(problems)
    saved = (can_logger.propagate, can_logger.level)
    can_logger.addHandler(handler)
    can_logger.propagate = False
    can_logger.setLevel(logging.WARNING)
    counter: Optional[_LineCountingFile] = None
    try:
        try:
            if suffix == ".gz":
                reader = can.LogReader(str(path))
            else:
                cls = _READERS[suffix]
                if issubclass(cls, TextIOMessageReader):
                    raw = open(path, "r", encoding="utf-8", errors="replace", newline=None)
                    counter = _LineCountingFile(raw)
                    reader = cls(counter)
                else:
                    reader = cls(str(path))
        except Exception as exc:
            raise TraceError(f"{path}: python-can cannot open it as a '{suffix}' log ({exc}); "
                             f"check the file is complete and its extension is right")
        with Progress(f"hhv-trace: reading {path.name}", total, enabled=None if progress else False) as bar:
            it = iter(reader)
            n = 0
            while True:
                try:
                    msg = next(it)
                except StopIteration:
                    break
                except Exception as exc:  # a reader choking on one line or object
                    problems.malformed_lines += 1
                    if counter is not None:
                        problems.note(f"line {counter.line_no}: {counter.last_line.strip()[:80]!r} "
                                      f"({type(exc).__name__}: {exc})")
                        reader = _resume(reader)
                        it = iter(reader)
                        continue
                    problems.truncated = True
                    problems.note(f"{suffix} reader stopped after {n} frames "
                                  f"({type(exc).__name__}: {exc})")
                    break
                n += 1
                if n % 4096 == 0:
                    if counter is not None:
                        bar.update(counter.chars)
                    else:
                        try:
                            bar.update(reader.file.tell())
                        except Exception:
                            pass
                yield msg
        declared = getattr(reader, "file_size", None)  # BLF headers declare their size
        if isinstance(declared, int) and 0 < total < declared and not problems.truncated:
            problems.truncated = True
            problems.note(f"{suffix} file is {total} bytes but its header declares {declared}: "
                          f"truncated after {n} frames")
        try:
            reader.stop()
        except Exception:
            pass
    finally:
        can_logger.removeHandler(handler)
        can_logger.propagate = saved[0]
        can_logger.setLevel(saved[1])
        if counter is not None:
            try:
                counter.close()
            except Exception:
                pass
