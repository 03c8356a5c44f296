"""pkdgrav3 parameter files: the thesis's nine files, overrides, checks, refusals, writing."""
import math
import time
import types

import pytest
from hypothesis import given, settings, strategies as st

from sphtest.io import params, safe_eval
from sphtest.errors import UserError

THESIS_FILES = [
    "blast_generate_blast_n0.par", "blast_relax_cosmology_relax_blast.par",
    "blast_run_cosmology_blast_ball.par", "blast_run_cosmology_blast_part.par",
    "sod_generate_sod_n0_left.par", "sod_generate_sod_n0_right.par",
    "sod_relax_cosmology_relax_sod_left.par", "sod_relax_cosmology_relax_sod_right.par",
    "sod_run_cosmology_sod.par",
]

# Reference §1.3: (achOutName, achInFile, nSteps, dDelta, dVelocityDamper, iLogInterval, iOutInterval,
#                  dConstGamma, (Lx, Ly, Lz), dKpcUnit, dMsolUnit, dEtaCourant, dSoft, dConstGamma source)
THESIS_TABLE = {
    "blast_generate_blast_n0.par": ("blast_n0", "ic_blast_grid_128.tipsy", 1, 0.05, 0.0, 1, 1,
                                    5 / 3, (1, 1, 1), 6, 2.65e9, 0.3, 0.02 / 128, "file"),
    "blast_relax_cosmology_relax_blast.par": ("relax_blast", "blast_ic_grid_isentrope.tipsy", 1600, 0.1, 0.01,
                                              1, 1, 5 / 3, (1, 1, 1), 6, 2.65e9, 0.3, 0.02 / 128, "file"),
    "blast_run_cosmology_blast_ball.par": ("blast_ball", "blast_ic_grid_isentrope_relaxed1600_bomb_ball.tipsy",
                                           300, 0.0005, 0.0, 1, 1, 5 / 3, (1, 1, 1), 6, 2.65e9, 0.3,
                                           0.02 / 128, "default"),
    "blast_run_cosmology_blast_part.par": ("blast_part", "blast_ic_grid_isentrope_relaxed1600_bomb_part.tipsy",
                                           300, 0.0005, 0.0, 1, 1, 5 / 3, (1, 1, 1), 6, 2.65e9, 0.3,
                                           0.02 / 128, "default"),
    "sod_generate_sod_n0_left.par": ("sod_n0_left", "ic_sod_grid_left_256_32_32.tipsy", 1, 0.05, 0.0, 1, 1,
                                     1.4, (1, 1 / 8, 1 / 8), 0.02, 1.96e4, 0.3, 0.02 / 256, "file"),
    "sod_generate_sod_n0_right.par": ("sod_n0_right", "ic_sod_grid_right_128_16_16.tipsy", 1, 0.05, 0.0, 1, 1,
                                      1.4, (1, 1 / 8, 1 / 8), 0.02, 1.96e4, 0.3, 0.02 / 128, "file"),
    "sod_relax_cosmology_relax_sod_left.par": ("relax_sod_left", "sod_ic_grid_isentrope_left.tipsy", 1600, 0.05,
                                               0.05, 2, 2, 1.4, (1, 1 / 8, 1 / 8), 0.02, 1.96e4, 0.3,
                                               0.02 / 256, "file"),
    "sod_relax_cosmology_relax_sod_right.par": ("relax_sod_right", "sod_ic_grid_isentrope_right.tipsy", 1600,
                                                0.05, 0.05, 1, 1, 1.4, (1, 1 / 8, 1 / 8), 0.02, 1.96e4, 0.3,
                                                0.02 / 128, "file"),
    "sod_run_cosmology_sod.par": ("sod", "sod_ic_grid_isentrope_relaxed1600_combined.tipsy", 100, 0.01, 0.0,
                                  1, 1, 1.4, (1, 1 / 16, 1 / 16), 0.02, 1.96e4, 0.4, 0.02 / 128, "file"),
}

# Reference §1.3: identical in all nine files.
THESIS_COMMON = dict(
    bMemUnordered=False, bNewKDK=True, bDualTree=False, bStandard=False, bMemSoft=True, dBoxSize=1000.0,
    bWriteIC=True, iSeed=314159265, dRedFrom=50.0, iStartStep=0, bDoDensity=False, bVDetails=True,
    bOverwrite=True, bParaRead=True, bParaWrite=False, bComove=False, bPeriodic=True, bEwald=False,
    bDoGravity=False, bEpsAccStep=True, dTheta=0.7, bDoGas=True, bNewSPH=True, bMeshlessHydro=False,
    bMemBall=True, bGasIsentropic=True, dFastGasFraction=0.01, nSmooth=32, dBallSizeLimit=1.0,
    dConstAlpha=1.5, dConstBeta=3.0, bGasBuiltinIdeal=True, bGasOnTheFlyPrediction=False,
    bGasInterfaceCorrection=False, bGasConsistentPrediction=True,
)


@pytest.fixture(scope="module")
def thesis(thesis_dir):
    return {name: params.load(thesis_dir / name) for name in THESIS_FILES}


@pytest.mark.parametrize("name", THESIS_FILES)
def test_thesis_file_values_match_reference_table(thesis, name):
    p = thesis[name]
    (out, infile, n, delta, damper, log_i, out_i, gamma, box, kpc, msol, eta_c, soft, gamma_src) = THESIS_TABLE[name]
    assert p.dialect == "2023"
    assert p["achOutName"] == out and p["achInFile"] == infile
    assert p["nSteps"] == n and type(p["nSteps"]) is int
    assert p["dDelta"] == delta and p["dVelocityDamper"] == damper
    assert (p["iLogInterval"], p["iOutInterval"]) == (log_i, out_i)
    assert p["dConstGamma"] == gamma and p.sources["dConstGamma"] == gamma_src
    assert params.box_lengths(p) == box
    assert p["dKpcUnit"] == kpc and p["dMsolUnit"] == msol
    assert p["dEtaCourant"] == eta_c and p["dSoft"] == soft
    for key, value in THESIS_COMMON.items():
        assert p[key] == value and type(p[key]) is type(value), key
        assert p.sources[key] == "file", key
    # never set: the defaults pkdgrav3 would use
    assert p["iKernelType"] == 0 and p.sources["iKernelType"] == "default"
    assert p["dEta"] == 0.2 and p.sources["dEta"] == "default"
    assert p["dHubble0"] == 2.8944050182330705 == math.sqrt(8 * math.pi / 3)
    assert not p.is_sphtest_only() and p.warnings == []
    params.check_for_builtin_engine(p)   # no gravity, SPH: the built-in engine can run all nine


def test_thesis_helpers_are_deleted_and_strings_built_as_python_does(thesis, thesis_dir):
    left = thesis["sod_generate_sod_n0_left.par"]
    assert left["dyPeriod"] == 0.125 and left.sources["dyPeriod"] == "file"   # 1.0/Nx*Ny, Nx=256, Ny=32
    assert left.lines["dyPeriod"] == 26
    assert "Nx" not in left.values and "math" not in left.values
    ball = thesis["blast_run_cosmology_blast_ball.par"]
    assert ball["achOutPath"] == "/cluster/scratch/ariess/blast_ball/{name}.{step:05d}{type}"
    assert "achOutPath" not in thesis["blast_generate_blast_n0.par"].explicit()


@pytest.mark.parametrize("name", THESIS_FILES)
def test_safe_interpreter_agrees_with_python_on_thesis_files(thesis_dir, name):
    """What pkdgrav3 does (exec the trusted fixture) and what sphtest does (never exec) agree."""
    text = (thesis_dir / name).read_text("utf-8")
    namespace = {}
    exec(compile(text, name, "exec"), namespace)   # trusted fixture only
    python = {k: v for k, v in namespace.items()
              if not k.startswith("_") and not isinstance(v, types.ModuleType)}
    ours = safe_eval.evaluate_module(text, name).values
    assert ours == python
    assert {k: type(v) for k, v in ours.items()} == {k: type(v) for k, v in python.items()}


def test_defaults_types_from_tables():
    d23, d33 = params.defaults("2023"), params.defaults("3.3")
    assert d23["bDoGravity"] is True and d23["nSmooth"] == 64 and d23["dConstGamma"] == 5 / 3
    assert d23["dxPeriod"] == 1.0 and "hydro_model" not in d23
    assert d33["dPeriod"] == [1.0, 1.0, 1.0] and d33["nSteps"] == [0] and "bDoGas" not in d33
    assert repr(d33["hydro_model"]) == "HYDRO_MODEL.NONE" and d33["hydro_model"] == 0
    for name, extra in params.SPHTEST_PARAMETERS.items():
        assert d23[name] == extra.default == d33[name]


# -- overrides ------------------------------------------------------------------------

def test_command_line_beats_file(thesis_dir):
    path = thesis_dir / "sod_generate_sod_n0_left.par"
    for tokens in (["-n", "0"], ["-n0"], ["-n=0"], ["--set", "nSteps=0"]):
        p = params.load(path, overrides=tokens)
        assert p["nSteps"] == 0 and p.sources["nSteps"] == "command line", tokens
        assert p.lines["nSteps"] == 31            # the file's line is still known
    p = params.load(path, overrides=["-GasIsentropic", "-o", "other", "-dt", "0.02", "+Ms"])
    assert p["bGasIsentropic"] is False and p.sources["bGasIsentropic"] == "command line"
    assert p["achOutName"] == "other" and p["dDelta"] == 0.02
    assert p["bMemSoft"] is True
    p = params.load(path, overrides={"bGasIsentropic": 0, "dEta": 1})
    assert p["bGasIsentropic"] is False and p["dEta"] == 1.0 and type(p["dEta"]) is float


def test_parse_overrides_flags_and_set():
    assert params.parse_overrides(["+GasIsentropic"], "2023") == {"bGasIsentropic": True}
    assert params.parse_overrides(["-GasIsentropic"], "2023") == {"bGasIsentropic": False}
    got = params.parse_overrides(["-n", "5", "--set", "achOutName=run 1", "--set=dSoft=0.02/128",
                                  "--set", "iSphDimension=2"], "2023")
    assert got == {"nSteps": 5, "achOutName": "run 1", "dSoft": 0.02 / 128, "iSphDimension": 2}
    got = params.parse_overrides(["-L", "1,0.125,0.125", "-n", "0",
                                  "--set", "hydro_model=HYDRO_MODEL.SPH"], "3.3")
    assert got["dPeriod"] == [1.0, 0.125, 0.125] and got["nSteps"] == [0]
    assert repr(got["hydro_model"]) == "HYDRO_MODEL.SPH"


@pytest.mark.parametrize("tokens, message", [
    (["-nSmoth", "3"], "unknown option '-nSmoth'"),
    (["+n"], "'+n' is for bool parameters"),
    (["-n"], "needs a value"),
    (["-n", "many"], "parameter 'nSteps' must be an int; got 'many'"),
    (["--set", "nSmoth=3"], "unknown parameter 'nSmoth'; did you mean 'nSmooth'?"),
    (["stray"], "unexpected argument 'stray'"),
])
def test_bad_overrides_refused(tokens, message):
    with pytest.raises(UserError, match=message.replace("(", r"\(").replace("?", r"\?").replace("+", r"\+")):
        params.parse_overrides(tokens, "2023")


# -- names, types, contradictions, dialects ---------------------------------------------

SOD_HEAD = "import math\nbDoGravity = 0\nbNewSPH = 1\nachInFile = 'ic.tipsy'\n"


def test_unknown_name_names_nearest():
    with pytest.raises(UserError) as err:
        params.loads(SOD_HEAD + "nSmoth = 32\n", "sod.par")
    assert str(err.value) == "sod.par:5: unknown parameter 'nSmoth'; did you mean 'nSmooth'?"
    with pytest.raises(UserError, match=r"sod.par:5: unknown parameter 'zzqq'; .*leading '_'"):
        params.loads(SOD_HEAD + "zzqq = 1\n", "sod.par")
    p = params.loads(SOD_HEAD + "nSmoth = 32\n", "sod.par", strict=False)
    assert "nSmoth" not in p.values and "did you mean 'nSmooth'" in p.warnings[0]
    # helpers are fine if private or deleted, as pkdgrav3 requires
    p = params.loads(SOD_HEAD + "_N = 64\nN = 2\nnSmooth = _N * N\ndel N\n")
    assert p["nSmooth"] == 128 and p.lines["nSmooth"] == 7


@pytest.mark.parametrize("line, message", [
    ("nSteps = 'ten'", "sod.par:5: parameter 'nSteps' must be an int; got 'ten'"),
    ("achInFile = 3", "sod.par:5: parameter 'achInFile' must be a str; got 3"),
    ("bGasIsentropic = 'yes'", "sod.par:5: parameter 'bGasIsentropic' must be a bool (0/1 or True/False); got 'yes'"),
    ("dEta = None", "sod.par:5: parameter 'dEta' must be a float; got None"),
    ("iSphDimension = 4", "sod.par:5: parameter 'iSphDimension' must be 1, 2 or 3; got 4"),
])
def test_wrong_type_refused(line, message):
    with pytest.raises(UserError) as err:
        params.loads(SOD_HEAD + line, "sod.par")
    assert str(err.value) == message


def test_numbers_convert_as_pkdgrav3():
    p = params.loads(SOD_HEAD + "nSteps = 2.9\nbGasIsentropic = 0.0\ndEta = 1\nnSmooth = True\n")
    assert (p["nSteps"], p["bGasIsentropic"], p["dEta"], p["nSmooth"]) == (2, False, 1.0, 1)
    assert type(p["dEta"]) is float and type(p["nSteps"]) is int


@pytest.mark.parametrize("text, first, second", [
    ("bGasOnTheFlyPrediction = 1\nbGasConsistentPrediction = True\n",
     "x.par:5: bGasOnTheFlyPrediction", "bGasConsistentPrediction = 1 (x.par:6)"),
    ("bMeshlessHydro = 1\n", "x.par:3: bNewSPH", "bMeshlessHydro = 1 (x.par:5)"),
])
def test_contradictions_name_both(text, first, second):
    with pytest.raises(UserError) as err:
        params.loads(SOD_HEAD + text, "x.par")
    assert str(err.value).startswith(first) and second in str(err.value)


def test_gas_without_solver_and_gravity_for_builtin_engine():
    with pytest.raises(UserError, match=r"x.par:1: bDoGas = 1 but neither bNewSPH nor bMeshlessHydro"):
        params.loads("bDoGas = 1\nachInFile = 'a'\n", "x.par")
    p = params.loads("bNewSPH = 1\nachInFile = 'a'\n", "x.par")      # bDoGravity left at pkdgrav3's 1
    assert params.hydro_solver(p) == "SPH"
    with pytest.raises(UserError) as err:
        params.check_for_builtin_engine(p)
    assert str(err.value).startswith("x.par: bDoGravity not set (default): bDoGravity = 1 (pkdgrav3's default) "
                                     "asks for gravity, which sphtest's built-in engine does not have")
    p = params.loads("bNewSPH = 1\nachInFile = 'a'\n", "x.par", overrides=["-g"])
    params.check_for_builtin_engine(p)


def test_dialect_recognised_forced_and_mixed():
    text = ("from PKDGRAV import HYDRO_MODEL\nhydro_model = HYDRO_MODEL.SPH\n"
            "dPeriod = [1, 0.125, 0.125]\nbDoGravity = False\nachInFile = 'a'\n")
    p = params.loads(text, "new.par")
    assert p.dialect == "3.3" and p["dPeriod"] == [1.0, 0.125, 0.125]
    assert repr(p["hydro_model"]) == "HYDRO_MODEL.SPH" and p["hydro_model"] == 1
    assert params.box_lengths(p) == (1.0, 0.125, 0.125) and params.hydro_solver(p) == "SPH"
    assert params.loads("dPeriod = 2\n", "c.par", dialect="3.3")["dPeriod"] == [2.0, 2.0, 2.0]
    assert params.loads("nSmooth = 3\n").dialect == "2023"
    with pytest.raises(UserError, match=r"mix.par:2: 'hydro_model' is a pkdgrav3 3.3 parameter but "
                                        r"'dxPeriod' \(line 1\) is 2023-only"):
        params.loads("dxPeriod = 1\nhydro_model = 1\n", "mix.par")
    with pytest.raises(UserError, match=r"old.par:1: unknown parameter 'dxPeriod': it is a pkdgrav3 2023 "
                                        r"parameter, not 3.3; did you mean 'dPeriod'\?"):
        params.loads("dxPeriod = 1\n", "old.par", dialect="3.3")
    with pytest.raises(UserError, match=r"must be a float or a list of 3"):
        params.loads("dPeriod = [1, 2]\n", "c.par", dialect="3.3")


def test_2023_dperiod_fills_unset_axes():
    p = params.loads("dPeriod = 2\ndzPeriod = 0.5\n")
    assert params.box_lengths(p) == (2.0, 2.0, 0.5)


def test_infile_warning_or_error(tmp_path):
    p = params.loads("nSteps = 1\n", "a.par")
    assert any("achInFile is not set" in w for w in p.warnings)
    with pytest.raises(UserError, match="a.par: achInFile is not set"):
        params.loads("nSteps = 1\n", "a.par", require_infile=True)


def test_missing_and_non_utf8_files(tmp_path):
    with pytest.raises(UserError, match="no such file; expected a pkdgrav3 parameter file"):
        params.load(tmp_path / "none.par")
    bad = tmp_path / "latin1.par"
    bad.write_bytes(b"nSteps = 1\n# Thomas\x92 code\n")
    with pytest.raises(UserError) as err:
        params.load(bad)
    assert str(err.value) == f"{bad}:2: not UTF-8 (byte 0x92); expected a UTF-8 text parameter file"
    assert "\n" not in str(err.value)


# -- refusals ---------------------------------------------------------------------------

MALICIOUS = [
    ('import os\nos.system("touch {x}")', 1, "'import os' is not allowed"),
    ('nSteps = 1\n__import__("os").system("touch {x}")', 2, "not allowed"),
    ('x = __import__("os")', 1, "dunder name '__import__'"),
    ('achInFile = open("{x}", "w")', 1, "calling 'open' is not allowed"),
    ('nSteps = (lambda: 1)()', 1, "lambdas are not allowed"),
    ('nSteps = eval("1")', 1, "calling 'eval' is not allowed"),
    ('exec("open(\'{x}\', \'w\')")', 1, "not allowed"),
    ('import math\nnSteps = math.__dict__', 2, "dunder name"),
    ('nSteps = ().__class__.__bases__', 1, "dunder name"),
    ('achInFile = "{{}}".format(1)', 1, "attribute access is not allowed"),
    ('achInFile = f"{{1}}"', 1, "f-strings are not allowed"),
    ('for i in [1]:\n    nSteps = i', 1, "loops are not allowed"),
    ('def f():\n    pass', 1, "function definitions are not allowed"),
    ('class A:\n    pass', 1, "class definitions are not allowed"),
    ('nSteps = [i for i in [1]]', 1, "comprehensions are not allowed"),
    ('nSteps = 9**9**9', 1, "too large"),
    ('achInFile = "a" * 10**9', 1, "too large"),
    ('achInFile = "%999999999d" % 1', 1, "too large"),
    ('nSteps = 1\n\nimport math\nnSteps = math.factorial(10**8)', 4, "too large"),
    ('_a = "x" * 900000\n_a = _a + _a', 2, "too large"),
    ('import subprocess', 1, "'import subprocess' is not allowed"),
    ('from os import system', 1, "'from os import ...' is not allowed"),
]


@pytest.mark.parametrize("source, line, reason", MALICIOUS)
def test_malicious_file_refused_with_place_and_nothing_runs(tmp_path, monkeypatch, source, line, reason):
    monkeypatch.chdir(tmp_path)
    marker = tmp_path / "X"
    path = tmp_path / "evil.par"
    path.write_text(source.format(x=marker), "utf-8")
    start = time.process_time()  # this process's CPU: other load on the machine must not fail it
    with pytest.raises(UserError) as err:
        params.load(path)
    assert time.process_time() - start < 2.0
    assert str(err.value).startswith(f"{path}:{line}: ") and reason in str(err.value)
    assert not marker.exists() and list(tmp_path.iterdir()) == [path]


def test_huge_integers_refused_before_computing():
    start = time.process_time()  # evaluating any of them would take minutes or exhaust memory
    for text in ("_x = 10**10**10", "_x = 2**(2**40)", "_x = (10**20000) * (10**20000)", "_x = 7 ** 10**8"):
        with pytest.raises(UserError, match="too large"):
            safe_eval.evaluate_module(text, "t.par")
    assert time.process_time() - start < 1.0
    assert safe_eval.evaluate_module("_x = 2**1000\nnSteps = _x // 2**999", "t.par").values == {"nSteps": 2}


# Files whose every value is within the per-value limits but whose sum is not: the
# whole-file budget refuses them fast, at the line that spends it.
BUDGET_BUSTERS = [
    ("".join(f"_s{i} = 'a'*999999\n" for i in range(1500)), "many strings at the per-value limit"),
    ("_a = [0]*166666\n" + "_b = _a\n" * 1000 + "_c = _a == _a\n" * 1000, "one big list used a thousand times"),
    ("_a = [0]*166666\n" + "_c = 0 in _a\n" * 1000, "a big list searched a thousand times"),
    ("_a = [0]*166666\n" + "_m = max(_a)\n" * 1000, "a big list walked by max"),
    ("_a = 'a'*500000\n" + "_a += 'b'\n" * 1000, "a big string grown a character at a time"),
    ("_a = [0]*20000\n" + "_b = [_a, _a, _a, _a, _a, _a, _a, _a, _a]\n" * 100, "lists of a big list"),
]


@pytest.mark.parametrize("text, what", BUDGET_BUSTERS, ids=[w for _, w in BUDGET_BUSTERS])
def test_whole_file_budget_refuses_many_values_under_the_per_value_limits(tmp_path, text, what):
    path = tmp_path / "big.par"
    path.write_text(text)
    assert path.stat().st_size < safe_eval.MAX_SOURCE_CHARS
    start = time.process_time()
    with pytest.raises(UserError) as err:
        params.load(path)
    assert time.process_time() - start < 5.0
    message = str(err.value)
    line = int(message.split(":")[1])
    assert message.startswith(f"{path}:") and "too much work" in message and "\n" not in message
    assert 2 <= line < len(text.splitlines())  # refused part-way, at the line that spent the budget


def test_budget_leaves_real_files_far_below_it(thesis_dir):
    for path in sorted(thesis_dir.glob("*.par")):
        interpreter = safe_eval._Interpreter(str(path), {})
        interpreter.run(safe_eval._parse(path.read_text(), str(path), "exec"))
        assert interpreter.work < safe_eval.MAX_WORK / 1000, path.name


@pytest.mark.parametrize("text, line, expected", [
    ("nSteps = 10**5000\n", 1, "parameter 'nSteps' must be an int within 64 bits; got an integer of about 5001 digits"),
    ("dDelta = 10**5000\n", 1, "parameter 'dDelta' must be a float; got an integer of about 5001 digits"),
    ("import math\nnSteps = 1\n_x = math.factorial(10**5000)\n", 3, "argument an integer of about 5001 digits too large"),
    ("nSteps = 1\nnSmooth = 3\0\n", 2, "a NUL byte at column 12; expected a text parameter file"),
])
def test_huge_integers_and_nul_bytes_get_one_line_with_their_place(tmp_path, text, line, expected):
    path = tmp_path / "x.par"
    path.write_text(text)
    with pytest.raises(UserError) as err:
        params.load(path)
    assert str(err.value).startswith(f"{path}:{line}: ") and expected in str(err.value), str(err.value)


def test_interpreter_covers_what_parameter_files_use():
    text = ('"""doc"""\nimport math\nN, M = 256, 32\nL = 1.0/N*M\nL2 = L if N > M else 0\nL2 += 1\n'
            'S = "%s_%05.2f" % ("ic", 1.5) + "-" * 3\nT = [1, 2][-1]\nU = abs(-2) + max(1, 2) + int(2.7)\n'
            'V = math.pi and not 0\nW = "ab"[1:]\nX = -math.inf\n')
    values = safe_eval.evaluate_module(text, "t.par").values
    assert values == {"N": 256, "M": 32, "L": 0.125, "L2": 1.125, "S": "ic_01.50---", "T": 2, "U": 6,
                      "V": True, "W": "b", "X": -math.inf}


# -- writing ----------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["sod_relax_cosmology_relax_sod_left.par", "blast_run_cosmology_blast_ball.par"])
def test_written_thesis_file_loads_back_identically(thesis, tmp_path, name):
    original = thesis[name]
    out = tmp_path / "copy.par"
    params.write(out, original.explicit(), comment="copy of the thesis file\nsecond line")
    again = params.load(out)
    assert again.values == original.values and again.sources == original.sources
    text = out.read_text("utf-8")
    assert text.startswith("# copy of the thesis file\n# second line\n")
    assert "# Gas\n" in text and "bNewSPH" in text and "sphtest-only" not in text


def test_written_3_3_file_with_extras_loads_back(tmp_path):
    values = {"hydro_model": 1, "dPeriod": [1, 0.1 + 0.2, 1e-300], "nSteps": 3, "dSoft": math.inf,
              "achOutPath": "out/{name}.{step:05d}{type}", "bSphBalsara": True, "dSphConductivity": 0.5,
              "bDoGravity": False}
    out = tmp_path / "new.par"
    params.write(out, values, dialect="3.3")
    text = out.read_text("utf-8")
    assert text.splitlines()[0] == ("# sphtest-only: uses sphtest parameters (bSphBalsara, dSphConductivity) "
                                    "that pkdgrav3 does not know")
    assert "from PKDGRAV import HYDRO_MODEL" in text and "import math" in text
    again = params.load(out)
    assert again.dialect == "3.3" and again.is_sphtest_only()
    assert again.explicit() == {"hydro_model": 1, "dPeriod": [1.0, 0.30000000000000004, 1e-300],
                                "nSteps": [3], "dSoft": math.inf, "achOutPath": "out/{name}.{step:05d}{type}",
                                "bSphBalsara": True, "dSphConductivity": 0.5, "bDoGravity": False}


def test_write_refuses_unknown_and_contradictory(tmp_path):
    with pytest.raises(UserError, match="did you mean 'nSmooth'"):
        params.write(tmp_path / "a.par", {"nSmoth": 3})
    with pytest.raises(UserError, match="bNewSPH = 1 contradicts bMeshlessHydro"):
        params.write(tmp_path / "a.par", {"bNewSPH": 1, "bMeshlessHydro": 1})
    assert list(tmp_path.iterdir()) == []


@settings(max_examples=60, deadline=None)
@given(x=st.floats(allow_nan=False), n=st.integers(-2**63, 2**63), s=st.text(max_size=30))
def test_write_load_roundtrip_exact(x, n, s):
    # Parameters no run reads, so any value of their type is valid (dDelta, achOutName have domains).
    text = params.dumps({"dTheta": x, "iSeed": n, "achTfFile": s})
    got = params.loads(text).explicit()
    assert got == {"dTheta": x, "iSeed": n, "achTfFile": s}
    assert math.copysign(1, got["dTheta"]) == math.copysign(1, x)
