"""The output checks themselves can fail (they are used by every study's test)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from .output_checks import assert_no_roundoff, assert_no_type3_fonts, significant_digits  # noqa: E402


def test_significant_digits():
    assert significant_digits("5.590000000000001") == 16
    assert significant_digits("5.59") == 3
    assert significant_digits("0.00120") == 2
    assert significant_digits("3.999009742e-05") == 10


def test_roundoff_check_catches_a_roundoff_cell(tmp_path):
    (tmp_path / "a.csv").write_text("x,y\n5.59,2.27\n")
    assert assert_no_roundoff(tmp_path) == 2
    (tmp_path / "b.csv").write_text("x\n2.2700000000000014\n")
    with pytest.raises(AssertionError, match="round-off"):
        assert_no_roundoff(tmp_path)


def test_type3_check_catches_type3_fonts(tmp_path):
    for fonttype in (3, 42):
        with plt.rc_context({"pdf.fonttype": fonttype}):
            fig, ax = plt.subplots()
            ax.set_title("text")
            fig.savefig(tmp_path / f"f{fonttype}.pdf")
            plt.close(fig)
    with pytest.raises(AssertionError, match="f3.pdf"):
        assert_no_type3_fonts(tmp_path)
    (tmp_path / "f3.pdf").unlink()
    assert assert_no_type3_fonts(tmp_path) == 1
