"""utils.training: a learned row's training success (or loss) over the first and last tenth of its training,
read from each of the records the trainers keep."""
import pytest

from vgpl_edu.utils.training import training_fields, training_loss, training_success


def test_success_bools_read_the_first_and_last_tenth():
    record = {"success": [False] * 10 + [True, False] * 40 + [True] * 10}
    assert training_success(record) == (0.0, 1.0)
    assert training_success(record, share=0.5) == (pytest.approx(20 / 50), pytest.approx(30 / 50))


def test_returns_count_a_positive_return_as_a_success():
    record = {"returns": [1.0, 0.0] * 5 + [0.0] * 80 + [0.9] * 10}
    assert training_success(record) == (0.5, 1.0)


def test_curve_rows_average_their_last_points_and_leave_the_first_unread():
    record = {"curve": [(100 * i, i / 19, 1.0) for i in range(20)]}  # (step, rate, alpha)
    first, last = training_success(record)
    assert first is None and last == pytest.approx((18 / 19 + 1) / 2)
    assert training_fields([record])["train_SR_first"] is None


def test_windowed_curve_is_episode_weighted():
    curve = {"steps": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10], "SR": [0.0, 0.5, 0, 0, 0, 0, 0, 0, 0.5, 1.0],
             "episodes": [1, 3, 1, 1, 1, 1, 1, 1, 3, 1]}
    assert training_success({"curve": curve}, share=0.2) == (pytest.approx(1.5 / 4), pytest.approx(2.5 / 4))


def test_windowed_curve_needs_one_count_per_window():
    with pytest.raises(ValueError, match="one 'SR' and one 'episodes' per window"):
        training_success({"curve": {"SR": [0.1, 0.2], "episodes": [3]}})


def test_a_record_without_success_is_refused_by_name():
    with pytest.raises(ValueError, match=r"no training success in a record with keys \['loss'\]"):
        training_success({"loss": [1.0]})
    with pytest.raises(ValueError, match="no training loss"):
        training_loss({"success": [True]})


@pytest.mark.parametrize("share", [0.0, -0.1, 0.6])
def test_share_outside_its_range_is_refused(share):
    with pytest.raises(ValueError, match=r"share must be in \(0, 0.5\]"):
        training_success({"success": [True, False]}, share=share)


def test_loss_is_read_within_the_last_phase_on_its_own_routes():
    record = {"loss": [9.0] * 10 + [2.0, 5.0] * 10, "phase": ["teacher"] * 10 + ["student", "student-extra"] * 10}
    # the student's own batches only: 10 losses of 2.0; the teacher's 9.0 and the extra batches' 5.0 are not read
    assert training_loss(record) == (2.0, 2.0)
    with pytest.raises(ValueError, match="20 losses and 3 phases"):
        training_loss({"loss": [1.0] * 20, "phase": ["a"] * 3})


def test_fields_average_seeds_and_a_seeds_records():
    a = {"success": [False] * 10 + [True] * 10}
    b = {"success": [True] * 20}
    out = training_fields([a, [a, b]], share=0.5)
    assert out["train_SR_first_seeds"] == [0.0, 0.5] and out["train_SR_last_seeds"] == [1.0, 1.0]
    assert out["train_SR_first"] == 0.25 and out["train_SR_last"] == 1.0


def test_fields_of_supervised_records_name_their_phase():
    rec = {"loss": [3.0] * 10 + [1.0] * 10, "phase": ["teacher"] * 10 + ["student"] * 10}
    out = training_fields([rec, rec], share=0.5)
    assert out == {"train_loss_first": 1.0, "train_loss_first_seeds": [1.0, 1.0], "train_loss_last": 1.0,
                   "train_loss_last_seeds": [1.0, 1.0], "train_loss_phase": "student"}
    plain = training_fields([{"loss": [3.0, 1.0]}], share=0.5)
    assert plain["train_loss_first"] == 3.0 and plain["train_loss_last"] == 1.0 and "train_loss_phase" not in plain


def test_the_learning_curve_at_its_tenths():
    from vgpl_edu.utils.training import training_tenths

    assert training_tenths({"success": [False] * 10 + [True] * 10}, parts=2) == [0.0, 1.0]
    assert training_tenths({"returns": [0.0, 1.0, 0.5, 0.0]}, parts=2) == [0.5, 0.5]
    assert training_tenths({"curve": [(100, 0.2), (200, 0.4), (300, 0.6)]}, parts=3) == pytest.approx([0.2, 0.4, 0.6])
    assert training_tenths({"curve": [(100, 0.2)]}, parts=2) == [None, 0.2]  # a part with no point
    with pytest.raises(ValueError, match="no training success"):
        training_tenths({"loss": [1.0]})
