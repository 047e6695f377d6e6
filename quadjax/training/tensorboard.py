"""TensorBoard logging of a training run (``train.py --logger tensorboard``), and a reader for its event files.

``metrics.jsonl`` stays the source of truth; `TensorBoardLogger` is a `quadjax.training.run.Callbacks` hook that
writes every numeric value of every metrics row (the evaluation results included: they are part of the row of
the update they follow) as a scalar at ``agent_steps``, to event files beside the run's ``metrics.jsonl``.
Several seeds of one ``--num-seeds`` run write to their own ``seed_<s>/`` directories, so
``tensorboard --logdir runs/`` shows them as separate runs. A resumed run purges the events from the resume
point on (``purge_step``), as ``metrics.jsonl`` is truncated there, so nothing appears twice.

The writer is tensorboardX (the optional extra ``quadjax[tensorboard]``): it writes TensorBoard's event files
without TensorFlow or the TensorBoard server. `read_scalars` parses those files independently (TFRecord framing
and the Event protocol buffer), so tests and scripts can read them back without TensorBoard.
"""

from __future__ import annotations

import math
import struct
import time
from collections.abc import Iterable
from pathlib import Path

from quadjax.training.run_dir import seed_dir

STEP_KEY = "agent_steps"
NOT_SCALARS = ("seed",)  # row keys that identify the run, not a metric


def _check_available() -> None:
    try:
        import tensorboardX  # noqa: F401
    except ImportError:
        raise ImportError("--logger tensorboard needs tensorboardX: pip install 'quadjax[tensorboard]'") from None


class TensorBoardLogger:
    """``on_metrics(seed, row)`` for `quadjax.training.run.Callbacks`; ``close()`` flushes the event files."""

    def __init__(self, run_dir: str | Path):
        _check_available()  # before anything is compiled
        self.run_dir = Path(run_dir)
        self._writers: dict[int, object] = {}

    def logdir(self, seed: int, multi_seed: bool) -> Path:
        return seed_dir(self.run_dir, seed) if multi_seed else self.run_dir

    def on_metrics(self, seed: int, row: dict) -> None:
        from tensorboardX import SummaryWriter
        from tensorboardX.proto.summary_pb2 import Summary

        step = int(row[STEP_KEY])
        writer = self._writers.get(seed)
        if writer is None:  # the first row after a (re)start: events at and after it are replaced
            writer = self._writers[seed] = SummaryWriter(
                str(self.logdir(seed, "seed" in row)), purge_step=step, flush_secs=30,
                filename_suffix=f".{time.time_ns()}",  # unique and ordered even within one second
            )
        values = [
            Summary.Value(tag=key, simple_value=float(value))
            for key, value in row.items()
            if key not in NOT_SCALARS and not isinstance(value, bool) and isinstance(value, int | float)
            and math.isfinite(value)
        ]
        # one event per row (not one per scalar, as add_scalar writes): the writer's queue is the cost
        writer._get_file_writer().add_summary(Summary(value=values), global_step=step)

    def close(self) -> None:
        for writer in self._writers.values():
            writer.close()
        self._writers.clear()


# ---------------------------------------------------------------------------------------------------------
def _records(path: Path) -> Iterable[bytes]:
    """The payloads of a TFRecord file: (uint64 length, uint32 crc, data, uint32 crc) per record."""
    data = path.read_bytes()
    i = 0
    while i + 12 <= len(data):
        (length,) = struct.unpack("<Q", data[i : i + 8])
        start = i + 12
        if start + length + 4 > len(data):
            break  # a record being written
        yield data[start : start + length]
        i = start + length + 4


def read_scalars(logdir: str | Path) -> dict[str, list[tuple[int, float]]]:
    """``{tag: [(step, value), ...]}`` of every scalar in the event files directly in ``logdir``, in file
    order; events purged by a later file's ``purge_step`` (a resume) are dropped, as TensorBoard does."""
    from tensorboardX.proto import event_pb2

    out: dict[str, list[tuple[int, float]]] = {}
    files = Path(logdir).glob("events.out.tfevents.*")
    for path in sorted(files, key=lambda p: (int(p.name.split(".")[3]), p.name)):  # by creation time
        for payload in _records(path):
            event = event_pb2.Event.FromString(payload)
            for value in event.summary.value:
                if value.HasField("simple_value"):
                    out.setdefault(value.tag, []).append((int(event.step), float(value.simple_value)))
            if event.HasField("session_log") and event.session_log.status == event_pb2.SessionLog.START:
                # tensorboardX writes a SessionLog.START at purge_step: drop what was logged from there on
                out = {t: [(s, v) for s, v in sv if s < event.step] for t, sv in out.items()}
    return out
