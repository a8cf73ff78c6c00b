"""The main job end to end: every file, every figure, and the report in a real (headless) browser."""
import base64
import io
import re
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

from flexarm.cli import main
from flexarm.report import run_all


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("all") / "results"
    assert run_all(out) == 0
    return out


def test_every_stage_writes_its_data(results):
    for rel in ("p1/solution.npz", "p1/solution.csv", "swingup/solution.npz", "swingup/summary.json",
                "track/swingup_lqr_small/trace.npz", "track/swingup_mpc_osqp_bounded/trace.csv",
                "animation.gif", "report.html", "summary.json", "config.toml", "task0/open_loop.csv",
                "pendubot/solution.npz", "pendubot/track/trace.npz", "robustness/scores.json", "robustness/runs.csv"):
        assert (results / rel).stat().st_size > 0, rel
    figures = {p.stem for p in (results / "figures").glob("*.png")}
    for name in ("p1_optimal_vs_desired", "p1_iterations", "p1_convergence", "p1_armijo_00",
                 "swingup_optimal_vs_desired", "swingup_iterations", "swingup_convergence",
                 "swingup_lqr_small_tracking", "swingup_lqr_large_errors", "swingup_mpc_set1_report_tracking",
                 "swingup_mpc_set2_terminal_errors", "p1_mpc_set1_terminal_tracking", "swingup_compare",
                 "pendubot_optimal_vs_desired", "robustness_scorecard", "robustness_region_lqr"):
        assert name in figures, name


def test_report_embeds_decodable_figures_and_the_animation(results):
    page = (results / "report.html").read_text()
    assert "http://" not in page and "https://" not in page  # self-contained
    images = re.findall(r'src="data:image/(png|gif);base64,([^"]+)"', page)
    assert len(images) == len(list((results / "figures").glob("*.png"))) + 1
    for kind, data in images:
        with Image.open(io.BytesIO(base64.b64decode(data))) as im:
            im.load()
            assert im.size[0] > 100 and im.format.lower() == kind
    assert "[versions]" in page and "swing-up" in page


def test_report_renders_in_a_headless_browser(results, tmp_path):
    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if browser is None:
        pytest.skip("no chromium on this machine (.ci/run installs Debian's chromium)")
    shot = tmp_path / "page.png"
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--hide-scrollbars", "--window-size=1100,2400",
           f"--screenshot={shot}", (results / "report.html").as_uri()]
    subprocess.run(cmd, check=True, timeout=120, capture_output=True)
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape[0] >= 2000
    # Not blank: many distinct colours, and the matplotlib blue of the plotted lines is on the page.
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 200
    blue = np.all(np.abs(img - [31, 119, 180]) < 25, axis=-1)
    assert blue.sum() > 500


def test_a_previous_result_is_not_overwritten(results, capsys):
    assert main(["all", "--out", str(results)]) == 2
    assert "--force" in capsys.readouterr().err
