import io

from taxpolicy.progress import Progress


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_captured_output_gets_a_line_every_interval_and_at_the_end():
    clock, out = Clock(), io.StringIO()
    bar = Progress(100, "train pick_and_lift", "steps", stream=out, tty=False, interval=30.0, clock=clock)
    for _ in range(10):  # 10 steps in 20 s: no line yet
        clock.t += 2.0
        bar.update(1)
    assert out.getvalue() == ""
    bar.set_postfix({"loss": "0.123"})
    for _ in range(10):  # crosses 30 s once
        clock.t += 2.0
        bar.update(1)
    lines = out.getvalue().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("[train pick_and_lift] 15/100 steps (15%)")
    assert "0.50 steps/s" in lines[0] and "ETA 2:50" in lines[0] and "loss=0.123" in lines[0]
    bar.close()
    bar.close()  # idempotent
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and lines[1].startswith("[train pick_and_lift] 20/100 steps (20%)")


def test_resumed_progress_rates_only_the_new_work_and_disabled_prints_nothing():
    clock, out = Clock(), io.StringIO()
    bar = Progress(10, "eval", "episodes", initial=6, stream=out, tty=False, clock=clock)
    clock.t = 60.0
    bar.update(2)
    assert "8/10 episodes" in bar.line() and "2.00 episodes/min" in bar.line() and "ETA 1:00" in bar.line()
    quiet = io.StringIO()
    with Progress(5, "demos", stream=quiet, tty=False, enabled=False, interval=0.0) as q:
        q.update(5)
    assert quiet.getvalue() == ""


def test_terminal_gets_a_live_bar():
    out = io.StringIO()
    with Progress(3, "demos", "demos", stream=out, tty=True) as bar:
        bar.update(3)
    assert "3/3" in out.getvalue() and "[demos]" not in out.getvalue()


def test_a_slow_unit_of_work_still_gets_lines():
    out = io.StringIO()
    bar = Progress(2, "eval hard", "episodes", stream=out, tty=False, interval=0.05)
    import time

    time.sleep(0.3)  # one "episode" six intervals long, no update()
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) >= 3 and all(line.startswith("[eval hard] 0/2 episodes") for line in lines)
