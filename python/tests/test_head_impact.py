"""The Python module against the reference cases of the Rust tests and against the command
line of the same build (CLI_BINARY): the same answers, the same tables, the same problems.
"""

import json
import os
import pathlib
import subprocess

import numpy as np
import pandas as pd
import pytest

import head_impact

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("CLI_BINARY", str(ROOT / "target" / "release" / "head-impact"))
REFERENCE = json.loads((ROOT / "tests" / "data" / "impact_cases.json").read_text())["cases"]
RIGID = json.loads((ROOT / "tests" / "data" / "rigid_cases.json").read_text())["cases"]

RIGID_BASE = {
    "model": "rigid",
    "head": {"mass": 4.5, "velocity": 0.0},
    "impactor": {"mass": 5.0, "velocity": 5.0},
    "contact": {"radius": 0.03, "e0": 200000.0, "e_inf": 400000.0, "gamma": 0.6, "tau_eps": 0.001},
}


def cli(*args, stdin=b""):
    done = subprocess.run([BIN, *args], input=stdin, capture_output=True, check=False)
    return done.returncode, done.stdout, done.stderr


def plain(value):
    """numpy arrays back to lists, to compare with the JSON of the command line."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [plain(v) for v in value]
    return value


def relative(got, want):
    return abs(got - want) / max(abs(want), 1e-300)


@pytest.mark.parametrize("case", REFERENCE, ids=[c["name"] for c in REFERENCE])
def test_reference_cases_within_the_rust_tests_bound(case):
    answer = head_impact.impact(case["request"])
    expect = case["expect"]
    for key in ("peak_force", "time_of_peak", "contact_duration", "impulse"):
        assert relative(answer[key], expect[key]) < 1e-10, key
    assert isinstance(answer["history"]["force"], np.ndarray)
    assert answer["history"]["force"].dtype == np.float64
    assert answer["history"]["time"].shape == (256,)


@pytest.mark.parametrize("index", range(0, len(RIGID), 10))
def test_rigid_cases_within_1e_12_of_the_independent_inversion(index):
    case = RIGID[index]
    answer = head_impact.impact(case["request"])
    expect = case["expected"]
    peak = expect["peak_force"]
    assert abs(answer["peak_force"] - peak) <= 1e-12 * peak
    assert relative(answer["contact_duration"], expect["contact_duration"]) < 1e-12


@pytest.mark.parametrize("case", REFERENCE[:3], ids=[c["name"] for c in REFERENCE[:3]])
def test_an_answer_is_the_command_lines_bytes_parsed(case):
    code, out, err = cli("solve", "-", stdin=json.dumps(case["request"]).encode())
    assert code == 0, err
    assert plain(head_impact.impact(case["request"])) == json.loads(out)


def test_a_rigid_summary_equals_the_command_line():
    request = dict(RIGID_BASE, history=False)
    code, out, _ = cli("solve", "-", stdin=json.dumps(request).encode())
    assert code == 0
    answer = head_impact.impact(request)
    assert "history" not in answer or answer["history"] is None
    assert answer == json.loads(out)


def test_an_invalid_request_raises_with_the_fields_the_service_names():
    request = json.loads(json.dumps(REFERENCE[0]["request"]))
    request["contact"]["gamma"] = 1.5
    request["head"]["thickness"] = 0.09
    with pytest.raises(head_impact.InvalidRequest) as raised:
        head_impact.impact(request)
    problem = raised.value
    assert problem.status == 422
    fields = [e["field"] for e in problem.errors]
    assert fields == ["head.thickness", "contact.gamma"]
    code, _, err = cli("solve", "-", stdin=json.dumps(request).encode())
    assert code == 2
    assert problem.problem == json.loads(err)
    assert isinstance(problem, head_impact.Problem)
    with pytest.raises(head_impact.MalformedRequest):
        head_impact.impact("{not json")


def study_table():
    return pd.DataFrame(
        {
            "impactor.velocity": [5.0, 3.0, 4.0, 6.0],
            "contact.gamma": [0.6, 0.3, 1.5, np.nan],
            "impactor.mass": [5.0, 2.0, 5.0, 1.0],
        },
        index=["a", "b", "c", "d"],
    )


def cli_study(tmp_path, table, usecols=None):
    """`head-impact study` of `table`'s CSV over RIGID_BASE, read back as a DataFrame (empty
    cells of number columns as NaN, of text columns as "")."""
    (tmp_path / "doe.csv").write_text(table.to_csv(index=False))
    (tmp_path / "base.json").write_text(json.dumps(RIGID_BASE))
    code, out, err = cli("study", str(tmp_path / "doe.csv"), "--base", str(tmp_path / "base.json"))
    assert code == 0, err
    (tmp_path / "out.csv").write_bytes(out)
    columns = usecols or pd.read_csv(tmp_path / "out.csv", nrows=0).columns
    numbers = [c for c in columns if c not in head_impact.TEXT_COLUMNS]
    return pd.read_csv(
        tmp_path / "out.csv",
        usecols=usecols,
        keep_default_na=False,
        na_values={c: [""] for c in numbers},
        dtype={"warnings": str, "problem": str},
    )


def test_a_study_is_the_command_lines_table(tmp_path):
    table = study_table()
    result = head_impact.study(table, base=RIGID_BASE)
    expected = cli_study(tmp_path, table)
    assert list(result.index) == ["a", "b", "c", "d"]
    pd.testing.assert_frame_equal(result.reset_index(drop=True), expected, check_exact=True)
    # Row c: gamma 1.5 is refused, naming the field; the others are solved.
    assert result.loc["c", "problem"].startswith("The request breaks rules of the contract")
    assert "contact.gamma: " in result.loc["c", "problem"]
    assert np.isnan(result.loc["c", "peak_force"])
    assert (result.loc[["a", "b", "d"], "problem"] == "").all()
    # A missing value keeps the base's: row d is the base's gamma 0.6.
    single = head_impact.impact(
        dict(RIGID_BASE, impactor={"mass": 1.0, "velocity": 6.0}, history=False)
    )
    assert result.loc["d", "peak_force"] == single["peak_force"]
    assert result.loc["d", "hic15"] == single["severity"]["rigid_head_acceleration"]["hic15"]["value"]
    assert result.attrs["units"]["peak_force"] == "N"
    assert result.attrs["units"]["impactor.velocity"] == "m/s"


def test_a_study_of_text_integer_and_long_float_columns_is_the_command_lines_table(tmp_path):
    """Numbers reach the engine as the float64s they are (no text in between loses a digit),
    integers and texts as the command line reads them from the same table's CSV; the inputs
    come back unchanged."""
    table = pd.DataFrame(
        {
            "model": ["rigid", None, "shells", "rigid"],
            "impactor.mass": [5, 2, 3, 1],
            "impactor.velocity": [0.1 + 0.2, 1.0 / 3.0, 7.0, np.nan],
            "contact.tau_eps": [1e-3, 2.5e-4, 1e-3, 1e-3 * (1 + 2**-52)],
        }
    )
    result = head_impact.study(table, base=RIGID_BASE)
    answer_columns = [c for c in result.columns if c not in table.columns]
    expected = cli_study(tmp_path, table, usecols=answer_columns)
    pd.testing.assert_frame_equal(result[answer_columns], expected, check_exact=True)
    pd.testing.assert_frame_equal(result[list(table.columns)], table, check_exact=True)
    # The shells row is refused for its missing shell fields; the others are solved.
    assert result["problem"][2] != "" and (result["problem"][[0, 1, 3]] == "").all()


def test_a_study_takes_a_list_of_dicts_and_names_unknown_columns():
    rows = [{"impactor.velocity": 5.0}, {"impactor.velocity": 6.0}]
    result = head_impact.study(rows, base=RIGID_BASE)
    assert list(result["problem"]) == ["", ""]
    assert result["peak_force"].iloc[1] > result["peak_force"].iloc[0]
    with pytest.raises(head_impact.InvalidRequest) as raised:
        head_impact.study([{"impactor.speed": 5.0}], base=RIGID_BASE)
    assert [e["field"] for e in raised.value.errors] == ["header.impactor.speed"]
    with pytest.raises(head_impact.InvalidRequest) as raised:
        head_impact.study(rows, base=dict(RIGID_BASE, sensitivities=True))
    assert [e["field"] for e in raised.value.errors] == ["base.sensitivities"]


def test_severity_fit_and_uncertainty_answer_as_the_service():
    t = np.linspace(0.0, 0.01, 201)
    pulse = 80.0 * np.sin(np.pi * t / 0.01)
    answer = head_impact.severity({"time": t, "acceleration": pulse, "unit": "g"})
    assert answer["samples"] == 201
    assert 80.0 * 0.99 < answer["peak_acceleration"]["value"] <= 80.0
    truth = head_impact.impact(dict(RIGID_BASE, output={"samples": 60}))
    fitted = head_impact.fit(
        {
            **{k: v for k, v in RIGID_BASE.items() if k != "contact"},
            "contact": {k: v for k, v in RIGID_BASE["contact"].items() if k != "e0"},
            "fit": ["e0"],
            "measured": {"time": truth["history"]["time"].tolist(), "force": truth["history"]["force"].tolist()},
        }
    )
    (e0,) = [p for p in fitted["parameters"] if p["name"] == "e0"]
    assert relative(e0["value"], RIGID_BASE["contact"]["e0"]) < 1e-6
    spread = head_impact.uncertainty(
        {"base": RIGID_BASE, "vary": {"impactor.velocity": {"uniform": {"min": 4.0, "max": 6.0}}}, "samples": 64, "seed": 7}
    )
    assert spread["solved"] == 64
    # The rigid law is linear in the closing speed: the mean peak force is that of 5 m/s.
    at_5 = head_impact.impact(dict(RIGID_BASE, history=False))["peak_force"]
    assert relative(spread["outputs"]["peak_force"]["mean"], at_5) < 1e-3


SOBOL_REQUEST = {
    "base": RIGID_BASE,
    "vary": {
        "impactor.velocity": {"uniform": {"min": 3.0, "max": 6.0}},
        "impactor.mass": {"uniform": {"min": 2.0, "max": 6.0}},
        "contact.gamma": {"uniform": {"min": 0.3, "max": 0.9}},
    },
    "samples": 1002,
    "seed": 5,
    "indices": "sobol",
}


def test_sobol_indices_are_salibs_of_the_same_samples():
    from SALib.analyze import sobol

    answer = head_impact.uncertainty(SOBOL_REQUEST)
    samples = head_impact.uncertainty_samples(SOBOL_REQUEST)
    names = list(SOBOL_REQUEST["vary"])
    d = len(names)
    # 200 whole blocks of d + 2 evaluations within the budget of 1002.
    assert answer["samples"] == len(samples) == 200 * (d + 2)
    assert (samples["problem"] == "").all()
    # The layout SALib reads: A, A with field i of B, B.
    x = samples[names].to_numpy().reshape(200, d + 2, d)
    a, b = x[:, 0, :], x[:, d + 1, :]
    for i in range(d):
        expected = a.copy()
        expected[:, i] = b[:, i]
        assert (x[:, 1 + i, :] == expected).all()
    problem = {"num_vars": d, "names": names, "bounds": [[0.0, 1.0]] * d}
    for output in ["peak_force", "time_of_peak", "impulse", "hic15"]:
        found = sobol.analyze(problem, samples[output].to_numpy(), calc_second_order=False, seed=1)
        ours = answer["outputs"][output]["sobol"]
        assert ours["blocks"] == 200
        for i, name in enumerate(names):
            assert abs(ours["indices"][name]["first_order"]["value"] - found["S1"][i]) <= 1e-9, (output, name)
            assert abs(ours["indices"][name]["total"]["value"] - found["ST"][i]) <= 1e-9, (output, name)


def test_a_peak_force_linear_in_velocity_gets_the_sobol_index_its_variance_share_predicts():
    """The rigid law is linear: F = v g(mass, gamma) with v independent of g, so
    S_v = Var(v) E[g]^2 / Var(F) and S_Tv = Var(v) E[g^2] / Var(F)."""
    request = dict(SOBOL_REQUEST, samples=12000)
    answer = head_impact.uncertainty(request)
    samples = head_impact.uncertainty_samples(request)
    v, force = samples["impactor.velocity"].to_numpy(), samples["peak_force"].to_numpy()
    # Rows A_B^(velocity) differ from A in the velocity alone: the force scales with it.
    blocks = force.reshape(-1, 5)
    speeds = v.reshape(-1, 5)
    assert np.allclose(blocks[:, 1] / blocks[:, 0], speeds[:, 1] / speeds[:, 0], rtol=1e-9, atol=0)
    g = force / v
    var_v, mean_v = (6.0 - 3.0) ** 2 / 12.0, 4.5
    var_f = (var_v + mean_v**2) * np.mean(g**2) - mean_v**2 * np.mean(g) ** 2
    velocity = answer["outputs"]["peak_force"]["sobol"]["indices"]["impactor.velocity"]
    for key, predicted in [
        ("first_order", var_v * np.mean(g) ** 2 / var_f),
        ("total", var_v * np.mean(g**2) / var_f),
    ]:
        lo, hi = velocity[key]["interval_95"]
        assert lo <= predicted <= hi, (key, predicted, velocity)
        assert hi - lo < 0.1, velocity


def test_help_says_what_to_pass_with_units():
    text = head_impact.study.__doc__
    for words in ("impactor.velocity", "(m/s)", "peak_force", "(N)", "problem", "base"):
        assert words in text
    assert "kg" in head_impact.impact.__doc__
    code, out, _ = cli("--version")
    assert code == 0
    assert out.decode().split() == ["head-impact", head_impact.__version__]


def test_the_readme_example_runs_and_answers_the_command_lines_table(tmp_path, monkeypatch):
    readme = (ROOT / "README.md").read_text()
    shell = readme.split("```sh\nprintf 'impactor.velocity", 1)[1].split("```", 1)[0]
    setup = "printf 'impactor.velocity" + "\n".join(shell.splitlines()[:2])
    subprocess.run(["bash", "-euo", "pipefail", "-c", setup], cwd=tmp_path, check=True)
    code = readme.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(code, scope)
    results = scope["results"]
    status, out, err = cli("study", "doe.csv", "--base", "base.json")
    assert status == 0, err
    (tmp_path / "cli.csv").write_bytes(out)
    expected = pd.read_csv(tmp_path / "cli.csv")
    assert list(results.columns) == list(expected.columns)
    assert results["peak_force"].tolist() == expected["peak_force"].tolist()
    assert results["hic15"].tolist() == expected["hic15"].tolist()
