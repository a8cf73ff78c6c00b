"""The main job end to end: every file, every figure, the report's tables, captions and animation (also in
a real, headless browser), and the config file it reads and writes. The job runs once for the module,
from a config file that changes a plan and a run."""
import base64
import contextlib
import html
import io
import json
import re
import shutil
import subprocess
import tomllib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from flexarm.app import config
from flexarm.viz import plotting
from flexarm.app.cli import main
from flexarm.errors import ConfigError
from flexarm.sim.goal import RunStatus
from flexarm.sim.metrics import tracking_metrics
from flexarm.app.pipeline import run_track
from flexarm.ocp.plans import solve_plan
from flexarm.app.report import BOUNDED_RUN, job_config, may_miss, run_all, tracking_runs
from flexarm.ocp.solution import Solution
from flexarm.sim.trace import Trace

SLOW = pytest.mark.slow  # the tests of the main job's results: it runs once for the module (two minutes)

GIVEN = """
[plans.p1.newton]
tol = 1e-6

[tracking.p1_lqr_small]
delta = [0.2, -0.3, 0.0, 0.0]

[versions]
flexarm = "0.0 (provenance only: not applied)"
"""


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    root = tmp_path_factory.mktemp("all")
    given = root / "given.toml"
    given.write_text(GIVEN)
    out = root / "results"
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        code = run_all(out, config_path=given)
    return SimpleNamespace(code=code, out=out, given=given, printed=printed.getvalue())


@pytest.fixture(scope="module")
def results(job):
    assert job.code == 0, job.printed[-3000:]
    return job.out


@pytest.fixture(scope="module")
def page(results):
    return (results / "report.html").read_text()


@pytest.fixture(scope="module")
def summary(results):
    return json.loads((results / "summary.json").read_text())


def table_rows(page: str) -> list[list[str]]:
    """The text of every table row of the page, cell by cell (tags and <wbr> removed)."""
    rows = []
    for row in re.findall(r"<tr>(.*?)</tr>", page, flags=re.S):
        cells = re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row, flags=re.S)
        rows.append([html.unescape(re.sub(r"<[^>]+>", "", c)).strip() for c in cells])
    return rows


def row_of(page: str, first: str) -> list[str]:
    (row,) = [r for r in table_rows(page) if r and re.sub(r" \([A-Z]\)$", "", r[0]) == first]
    return row


@SLOW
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
                 "pendubot_optimal_vs_desired", "robustness_scorecard", "robustness_region_tvlqr"):
        assert name in figures, name
    assert not list(results.parent.glob(".results.*"))  # the staging directory became results/


@SLOW
def test_report_embeds_decodable_figures_and_the_animation(results, page):
    assert "http://" not in page and "https://" not in page  # self-contained
    images = re.findall(r'src="data:image/(png|gif);base64,([^"]+)"', page)
    assert len(images) == len(list((results / "figures").glob("*.png"))) + 2  # the two GIFs: task 5, the global board
    for kind, data in images:
        with Image.open(io.BytesIO(base64.b64decode(data))) as im:
            im.load()
            assert im.size[0] > 100 and im.format.lower() == kind
    assert "[versions]" in page and "swing-up" in page


@SLOW
def test_statuses_come_from_the_one_success_test(summary, page):
    # The report once showed "ok" for the swing-up runs of the report's Q_T, 2.98 and 3.10 rad off.
    for name, t in summary["tracking"].items():
        final = np.array(t["final_error_per_state"], dtype=float)  # null (stopped early) reads as NaN
        reached = bool(np.all(np.abs(final) < t["goal_tolerance"]))
        assert t["status"] in {s.value for s in RunStatus}
        assert (t["status"] == "success") == reached, name
        assert row_of(page, name)[2] == t["status"], name
    for name in ("swingup_mpc_set1_report", "swingup_mpc_set2_report"):
        assert summary["tracking"][name]["status"] == "missed" and summary["tracking"][name]["final_error"] > 1
    assert summary["missed"] == ["swingup_mpc_set1_report", "swingup_mpc_set2_report"]


@SLOW
def test_the_job_succeeds_only_when_what_must_succeed_did(job):
    assert job.code == 0
    assert "tracking: 2 of 13 runs missed their goal" in job.printed
    assert "swingup_mpc_set1_report, swingup_mpc_set2_report" in job.printed
    assert f"open {job.out / 'report.html'}" in job.printed  # the results, not the staging directory
    allowed = [n for n, cfg in tracking_runs().items() if may_miss(cfg)]
    assert allowed == ["swingup_mpc_set1_report", "swingup_mpc_set2_report"]


@SLOW
def test_the_config_file_is_honoured(results, summary, page):
    written = tomllib.loads((results / "config.toml").read_text())
    assert set(written) == {"arm", "plans", "tracking", "versions"}
    assert written["plans"]["p1"]["newton"]["tol"] == 1e-6 and written["plans"]["swingup"]["newton"]["tol"] == 1e-5
    assert written["tracking"]["p1_lqr_small"]["delta"] == [0.2, -0.3, 0.0, 0.0]
    assert written["versions"]["flexarm"] != "0.0 (provenance only: not applied)"
    assert summary["tracking"]["p1_lqr_small"]["delta"] == [0.2, -0.3, 0.0, 0.0]
    # The prose and the tables take their numbers from the configs.
    text = html.unescape(page)
    assert "stopped when Σ‖Δu‖² < 1e-6" in text and "stopped when Σ‖Δu‖² < 1e-5" in text
    assert row_of(page, "p1_lqr_small")[1] == "(0.2, -0.3, 0, 0)"
    assert row_of(page, "p1_lqr_large")[1] == "(0.5, -0.6, 0.2, 0.2)"


@SLOW
def test_the_written_config_reproduces_the_run(job, results, summary):
    again = job_config(results / "config.toml")
    given = job_config(job.given)
    assert again.arm == given.arm and again.plans == given.plans
    assert {n: c for n, c in again.tracking.items() if n != BOUNDED_RUN} == \
           {n: c for n, c in given.tracking.items() if n != BOUNDED_RUN}
    for name, cfg in again.tracking.items():  # the bound the run computed is written down
        assert config.to_dict(cfg) == summary["tracking"][name]["config"], name
    assert again.tracking[BOUNDED_RUN].mpc.u_max is not None
    # A piece of the job, repeated from the file, gives the same numbers.
    problem, sol = solve_plan(again.plans["p1"])
    assert sol.cost == pytest.approx(summary["plans"]["p1"]["cost"], rel=1e-12)
    m = tracking_metrics(run_track(again.tracking["p1_lqr_small"], problem.model, sol.xs, sol.us))
    before = summary["tracking"]["p1_lqr_small"]
    assert m["final_error"] == pytest.approx(before["final_error"], rel=1e-9)
    assert m["rms_error"] == pytest.approx(before["rms_error"], rel=1e-9)


@pytest.mark.parametrize("text, message", [
    ("[plan]\ntol = 1e-6\n", "unknown table(s) ['plan']"),
    ("tol = 1e-6\n", "unknown table(s) ['tol']"),
    ("[arm]\nmass = 2.0\n", "unknown arm parameter(s) ['mass']"),
    ("[plans.p3.newton]\ntol = 1.0\n", "unknown plans ['p3']"),
    ("[plans.p1]\ntolerance = 1.0\n", "unknown setting 'tolerance' in [plans.p1]"),
    ("[plans.p1]\nproblem = 'swingup'\n", "[plans.p1] problem = 'swingup' is not this entry's own"),
    ("[plans.p1.arm]\nm1 = 2.0\n", "[plans.p1] cannot set the arm"),
    ("[tracking.p1_lqr_huge]\nseed = 1\n", "unknown tracking ['p1_lqr_huge']"),
    ("[tracking.p1_lqr_small]\npreset = 'dp-c1.1'\n", "preset in [tracking.p1_lqr_small] is not read by 'flexarm all'"),
    ("[tracking.p1_lqr_small.mpc]\nhorizon = 10\n", "mpc in [tracking.p1_lqr_small] is for the MPC, which 'track tvlqr' does not run"),
    ("[tracking.p1_mpc_set1_report.mpc]\nhorizon = 'x'\n", "horizon = 'x' is not a valid value"),
    ("[tracking.p1_mpc_set1_report]\ncontroller = 'tvlqr'\n", "controller = 'tvlqr' is not this entry's own"),
])
def test_all_refuses_what_it_cannot_honour_before_any_work(tmp_path, text, message):
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        run_all(tmp_path / "out", config_path=path)
    assert message in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "out").exists()


def test_all_with_a_bad_config_is_one_line_and_exit_2(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text("[track]\ndelta = [0.1, 0.0, 0.0, 0.0]\n")
    assert main(["all", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("flexarm: error:") and "unknown table(s) ['track']" in err and err.count("\n") == 1


@SLOW
def test_the_parameter_table_has_units(page):
    units = {r[0]: r[2] for r in table_rows(page) if len(r) == 4 and r[0] in ("m1", "l1", "I1", "g", "f1", "a", "d")}
    assert units == {"m1": "kg", "l1": "m", "I1": "kg m²", "g": "m/s²", "f1": "N m s/rad", "a": "kg m²", "d": "N m"}


@SLOW
def test_figures_have_captions_that_say_what_they_show(page):
    captions = [html.unescape(c) for c in re.findall(r"<figcaption>(.*?)</figcaption>", page, flags=re.S)]
    assert len(captions) == len(re.findall(r"<figure>", page))
    for c in captions:  # not the file name with spaces, as it was
        assert len(c.split()) >= 8 and not re.fullmatch(r"[a-z0-9 \-]+", c), c


@SLOW
def test_benchmark_scores_only_on_swing_up_rows(page, summary):
    for name, t in summary["tracking"].items():
        score = row_of(page, name)[-1]
        if t["plan"] == "p1":
            assert score == "—", name
        else:
            assert float(score) == pytest.approx(t["criteria"]["score"], abs=6e-3), name


@SLOW
def test_iteration_counts_match_the_plots(results, page):
    for name in ("p1", "swingup"):
        sol = Solution.load(results / name / "solution.npz")
        row = row_of(page, name)
        # The convergence figure draws one point per iteration, numbered from 0.
        assert int(row[2]) == len(sol.history) == len(sol.du_squared) and int(row[3]) == sol.nit
        assert f"each of the {len(sol.history)} iterations" in page


@SLOW
def test_numbers_are_rounded_for_reading(page):
    cells = re.findall(r'<td class="n">([^<]*)</td>', page)
    assert len(cells) > 100
    for c in cells:
        if re.fullmatch(r"-?\d+", c):  # counts and sample numbers are whole
            continue
        digits = re.sub(r"e-?\d+$", "", c).lstrip("-").replace(".", "").lstrip("0")
        assert len(digits) <= 4, c
    assert row_of(page, "swingup_mpc_set1_report")[3] == "2.98"


@SLOW
def test_the_animation_plays_in_real_time(results):
    trace = Trace.load(results / "track" / "swingup_lqr_small" / "trace.npz")
    with Image.open(results / "animation.gif") as im:
        total = 0
        for i in range(im.n_frames):
            im.seek(i)
            total += im.info["duration"]
    assert total == pytest.approx(1000 * (trace.time[-1] - trace.time[0]), rel=0.01)


def test_robustness_figures_have_units_and_colour_keys():
    curves = json.loads((Path(__file__).parents[1] / "data" / "robustness_quick.json").read_text())["curves"]
    pushes = plotting.robustness_curves(curves, "perturbations")
    ax = pushes.axes[0]
    assert not ax.lines  # outcomes per profile, not a line through 0 and 1
    assert [t.get_text() for t in pushes.legends[0].get_texts()] == ["reached the goal", "missed"]
    assert "profile" in ax.get_xlabel()
    for criterion, unit in (("delay", "[s]"), ("torque_noise", "[N m]"), ("velocity_noise", "[rad/s]"),
                            ("model", "[× nominal]")):
        fig = plotting.robustness_curves(curves, criterion)
        assert all(unit in a.get_xlabel() or "[N m s/rad]" in a.get_xlabel() for a in fig.axes), criterion
        assert fig.legends, criterion
    rows = [{"controller": "lqr", "criterion": "region", "parameter": f"{d2:g}", "value": d1, "success": d1 < 0.5}
            for d1 in (-1.0, 0.0, 1.0) for d2 in (-1.0, 0.0, 1.0)]
    region = plotting.robustness_region(rows, "lqr")
    assert [t.get_text() for t in region.legends[0].get_texts()] == ["reached the goal", "missed"]
    assert "[rad]" in region.axes[0].get_xlabel() and "[rad]" in region.axes[0].get_ylabel()


def _browser():
    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if browser is None:
        pytest.skip("no chromium on this machine (.ci/run installs Debian's chromium)")
    return browser


def _browser_flags(tmp_path):
    return ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            f"--user-data-dir={tmp_path / 'profile'}"]


@SLOW
def test_report_renders_in_a_headless_browser(results, tmp_path):
    browser = _browser()
    shot = tmp_path / "page.png"
    cmd = [browser, *_browser_flags(tmp_path), "--hide-scrollbars", "--window-size=1100,2400",
           f"--screenshot={shot}", (results / "report.html").as_uri()]
    subprocess.run(cmd, check=True, timeout=120, capture_output=True)
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape[0] >= 2000
    # Not blank: many distinct colours, and the matplotlib blue of the plotted lines is on the page.
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 200
    blue = np.all(np.abs(img - [31, 119, 180]) < 25, axis=-1)
    assert blue.sum() > 500


PROBE = """<script>
const tables = [...document.querySelectorAll("table")].map(t => t.scrollWidth - t.parentElement.clientWidth);
const lines = [...document.querySelectorAll(".nw")].map(s => s.getClientRects().length);
document.title = JSON.stringify({page: document.documentElement.scrollWidth - window.innerWidth, tables, lines});
</script></body>"""


@SLOW
def test_tables_are_readable_600_px_wide(page, tmp_path):
    browser = _browser()
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", PROBE))
    cmd = [browser, *_browser_flags(tmp_path), "--window-size=600,2000", "--virtual-time-budget=5000",
           "--dump-dom", probe.as_uri()]
    dom = subprocess.run(cmd, check=True, timeout=120, capture_output=True, text=True).stdout
    found = json.loads(html.unescape(re.search(r"<title>(.*?)</title>", dom).group(1)))
    assert found["page"] <= 0  # nothing sticks out sideways
    assert len(found["tables"]) >= 9 and max(found["tables"]) <= 0  # no table needs scrolling
    assert found["lines"] and set(found["lines"]) == {1}  # δ and the other kept-together cells on one line


@SLOW
def test_a_previous_result_is_not_overwritten(results, capsys):
    assert main(["all", "--out", str(results)]) == 2
    assert "--force" in capsys.readouterr().err


@SLOW
def test_the_boards_rows_are_in_the_report(results, page, summary):
    """The main job runs the suite's boards for the TV-LQR baseline: the full robustness v2 grid gives the
    suite's own 131 of 210 model runs, and both rows are on the page with the published ones."""
    rob = json.loads((results / "benchmark" / "robustness-v2" / "row.json").read_text())
    assert rob["criteria"]["model"] == pytest.approx(131 / 210) and rob["runs"] == 722
    assert summary["boards"]["performance-v2"]["score"] == pytest.approx(0.375, abs=0.005)
    assert "RealAIGym boards" in page and "AR-EAPO 0.913" in page


@SLOW
def test_the_controller_gallery_is_in_the_report(results, page, summary):
    """The board designs' rows, beside the published ones: tvlqr-robust tops robustness v2 and beats DP's
    TV-LQR on performance v2 too, tvlqr-rate tops performance v2; the NMPC swings up again on the global board."""
    g = summary["gallery"]
    gallery = page[page.index("Controller gallery"):]
    assert list(g)[0] == "champion" and gallery.index("flexarm champion") < gallery.index("flexarm tvlqr-baseline")
    champion = {b: g["champion"][b]["score"] for b in ("robustness-v2", "performance-v2", "global")}
    assert champion == pytest.approx({"robustness-v2": 0.9635, "performance-v2": 0.7004, "global": 0.8217}, abs=5e-4)
    assert g["tvlqr-robust"]["robustness-v2"]["score"] > 0.913  # AR-EAPO, the published best
    assert g["tvlqr-robust"]["performance-v2"]["score"] > 0.526  # DP's TV-LQR
    assert g["tvlqr-rate"]["performance-v2"]["score"] >= 0.70  # above History SAC's 0.682, the published best
    assert g["nmpc-global"]["global"]["score"] > 0.7 and g["nmpc-global"]["global"]["criteria"]["n_swingups"] >= 14
    assert g["nmpc-recover"]["global"]["score"] > 0.799  # above VIMPPI, the published best
    assert g["tvlqr-nmpc"]["global"]["score"] > 0.7  # the hand-over: the TV-LQR's row and a swing-up again
    assert g["tvlqr-nmpc"]["performance-v2"]["score"] == pytest.approx(g["tvlqr-robust"]["performance-v2"]["score"])
    # Every row reports its calls against the 2 ms sample; whether they keep it is bench/bench_nmpc.py's to
    # measure (a timed assertion here failed when the slow set shared the two cores with its compiles).
    assert all(r["step_time_us"]["budget"] == 2000.0 and 0 < r["step_time_us"]["median"] <= r["step_time_us"]["p99"]
               for rows in g.values() for r in rows.values())
    row = json.loads((results / "benchmark" / "tvlqr-robust" / "robustness-v2" / "row.json").read_text())
    assert row["runs"] == 722
    assert "Controller gallery" in page and "VIMPPI (published)" in page
    from PIL import Image

    with Image.open(results / "benchmark" / "global.gif") as gif:  # 20 s of the global board at 10 frames/s
        assert gif.n_frames == 200 and "nmpc-global swinging up again after each reset" in page


def test_a_failed_job_stops_its_worker_rather_than_wait_for_its_queue():
    """The main job's worker process (the benchmark pendubot, the gallery, the animation and half the figures): an
    error in the job, Ctrl-C
    included, stops it, so that the error comes out now and nothing is left writing into the results."""
    import os
    import time

    from flexarm.app.report import _worker

    started = time.perf_counter()
    with pytest.raises(RuntimeError, match="the job failed"):
        with _worker() as worker:
            pid = worker.submit(os.getpid).result()
            worker.submit(time.sleep, 120)
            raise RuntimeError("the job failed")
    assert time.perf_counter() - started < 60
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
