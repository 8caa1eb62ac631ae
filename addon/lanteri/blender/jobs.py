"""Slow steps (segmentation, set-up) in a worker thread, so the UI never freezes.

The core releases the GIL in its long calls, so a ``threading.Thread`` runs them while Blender's
event loop keeps drawing; a modal operator polls ``Job.done`` from its timer. Only the worker
touches the core objects it builds until it is done (they are not safe to share between threads),
and only the main thread touches ``bpy``. Cancelling stops the core's long calls (segmentation,
registration, set-up) through their progress callback within a second; the job's result is
dropped either way.
"""

import threading
import time


class Job:
    """Runs ``work(job)`` in a daemon thread; ``work`` may set ``job.progress`` (0..1) and
    ``job.stage`` and should return early when ``job.cancelled`` is set."""

    def __init__(self, work, stage=""):
        self.progress = 0.0
        self.stage = stage
        self.cancelled = False
        self.result = None
        self.error = None
        self.started = time.perf_counter()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(work,), daemon=True)
        self._thread.start()

    def _run(self, work):
        try:
            self.result = work(self)
        except BaseException as error:  # handed to the main thread, which reports it
            self.error = error
        finally:
            self._done.set()

    @property
    def done(self):
        return self._done.is_set()

    @property
    def seconds(self):
        return time.perf_counter() - self.started

    def wait(self, timeout=None):
        """Blocks until done (scripts and tests); returns the result or raises the error."""
        self._done.wait(timeout)
        if not self.done:
            raise TimeoutError(f"{self.stage} did not finish in {timeout} s")
        if self.error is not None:
            raise self.error
        return self.result

    def cancel(self):
        self.cancelled = True

    def report_progress(self, fraction, stage=None):
        """A core progress callback: records it, and returns False to stop when cancelled."""
        self.progress = float(fraction)
        if stage:
            self.stage = stage
        return not self.cancelled

    def part(self, begin, end):
        """A progress callback for one step that spans [begin, end] of this job."""
        return lambda fraction, stage=None: self.report_progress(
            begin + (end - begin) * float(fraction), stage)
