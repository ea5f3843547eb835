"""herd.io.progress: off a terminal, a progress bar writes a few plain lines, not carriage-return redraws."""

import io

from herd.io.progress import ProgressBar


def test_off_a_terminal_the_bar_writes_plain_lines_at_most_every_interval():
    out = io.StringIO()  # not a terminal, like CI's log or nohup's file
    with ProgressBar(total=5000, file=out, unit="step") as bar:
        for i in range(5000):
            bar.update(1)
            if i % 100 == 0:
                bar.set_postfix(boxes=f"{i / 1000:.1f}")  # the trainers' per-log postfix: no line of its own
    text = out.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert 1 <= len(lines) <= 3, lines  # the first draw, the last, and none between within 30 s
    assert "5000/5000" in lines[-1]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_it_is_tqdm_as_usual():
    out = _Terminal()
    with ProgressBar(total=3, file=out, mininterval=0) as bar:
        for _ in range(3):
            bar.update(1)
    assert "\r" in out.getvalue() and not bar.plain
