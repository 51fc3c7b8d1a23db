"""How glint.ray sizes its frame tasks (glint._batches): one frame a task until a time is known,
then about a second of frames a task, fewer as the run ends; or a fixed number."""

from __future__ import annotations

from glint._batches import SHARES_PER_SLOT, TARGET_S, BatchSizer


def test_first_tasks_take_one_frame_then_about_a_second():
    b = BatchSizer(slots=2)
    assert b.next(360) == 1
    b.measured(1, 0.4)  # a worker's first frame, with its start and the meshes' reading
    assert b.next(359) == 2  # 1 s at 0.4 s a frame
    b.measured(2, 0.04)  # 20 ms a frame from then on
    # The two last tasks: (0.44 s) / (3 frames) a frame.
    assert b.next(355) == int(TARGET_S / (0.44 / 3))
    b.measured(10, 0.2)
    # The first frame's slowness is forgotten: 0.24 s / 12 frames is 50 frames a second, but
    # 355 frames left over 2 slots times SHARES_PER_SLOT caps it.
    assert b.next(355) == min(50, int(355 / (2 * SHARES_PER_SLOT)))


def test_the_last_tasks_shrink_to_one_frame():
    b = BatchSizer(slots=2)
    b.measured(100, 0.5)  # very fast frames: time alone would ask for 200 a task
    sizes, left = [], 100
    while left:
        n = b.next(left)
        assert 1 <= n <= left
        sizes.append(n)
        left -= n
    assert sizes[0] == 100 // (2 * SHARES_PER_SLOT)
    assert sizes == sorted(sizes, reverse=True) and sizes[-1] == 1
    assert b.next(0) == 0


def test_a_fixed_size_is_kept():
    b = BatchSizer(slots=4, fixed=5)
    assert [b.next(n) for n in (12, 7, 2)] == [5, 5, 2]
    b.measured(5, 100.0)
    assert b.next(12) == 5
