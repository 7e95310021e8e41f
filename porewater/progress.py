"""Progress on stderr: tqdm bars on a terminal (one for the phases, one for the stages),
plain log lines otherwise; silent off rank 0."""
from __future__ import annotations

import sys


class Progress:
    PHASES = 4  # seat (with pack), calibrate, undrained, dissipate

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.tty = enabled and sys.stderr.isatty()
        self.phase_bar = self.bar = None
        if self.tty:
            from tqdm import tqdm

            self.phase_bar = tqdm(total=self.PHASES, desc="phases", unit="phase", file=sys.stderr, position=0)

    def log(self, text: str) -> None:
        if not self.enabled:
            return
        if self.phase_bar is not None:
            self.phase_bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def phase(self, text: str) -> None:
        """A phase is done (or found done on resume)."""
        self.log(text)
        if self.phase_bar is not None:
            self.phase_bar.update(1)

    def stages(self, total: int, done: int) -> None:
        if self.tty:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, desc="dissipate", unit="stage", file=sys.stderr,
                            position=1, leave=False)

    def advance(self, text: str) -> None:
        self.log(text)
        if self.bar is not None:
            self.bar.update(1)

    def close(self) -> None:
        for bar in (self.bar, self.phase_bar):
            if bar is not None:
                bar.close()
        self.bar = self.phase_bar = None
