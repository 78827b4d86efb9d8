"""The README's results table is the one the committed `make paper` results give (so no
figure there can go stale or be typed by hand)."""
import pathlib

from uav_crowd_eval.readme_block import BEGIN, END, block, readme_block_of, rewrite

ROOT = pathlib.Path(__file__).resolve().parents[2]
RESULTS = ROOT / "docs" / "results" / "paper"


def test_the_readme_holds_the_block_the_committed_results_give():
    assert readme_block_of(ROOT / "README.md") == block(RESULTS), \
        "README's results block is stale: python -m uav_crowd_eval.readme_block docs/results/paper README.md"


def test_rewrite_replaces_only_the_block(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\n{BEGIN}\nold figures\n{END}\n\nafter\n")
    assert rewrite(readme, RESULTS) is True
    text = readme.read_text()
    assert text.startswith("# title\n\n" + BEGIN) and text.endswith(END + "\n\nafter\n")
    assert "old figures" not in text and readme_block_of(readme) == block(RESULTS)
    assert rewrite(readme, RESULTS) is False   # a second run changes nothing
