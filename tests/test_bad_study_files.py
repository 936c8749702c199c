"""Bad study files: exit 2, one line naming the file, the field and the value, no traceback."""

import subprocess
import sys

import pytest
from typer.testing import CliRunner

from chassisopt.cli import app

GOOD = """
[study]
name = "ok"
model = "python:counting_model:evaluate"
seed = 1

[model]
conditions = ["a"]

[variables.u]
lower = 0.0
upper = 2.0

[variables.v]
lower = -1.0
upper = 1.0

[indexes.f1]
[indexes.f2]

[doe]
n = 16
"""

QUARTER = """
[study]
name = "qc"
model = "quarter_car"

[variables.spring_stiffness]
lower = 18.0
upper = 30.0
unit = "N/mm"

[doe]
n = 16
"""

BATCH = f"""
[study]
name = "b"
model = "batch"

[variables.u]
lower = 0.0
upper = 1.0

[model.batch]
command = [{sys.executable!r}, "solver.py", "{{{{ u }}}}"]
templates = {{ "in.txt" = "in.tpl" }}
files = ["solver.py"]
timeout = 5.0
error_patterns = ["ERROR"]

[model.batch.outputs.out]
file = "out.txt"
format = "key_value"

[model.batch.conditions.a]
parameters = {{ mass = 400.0 }}

[model.batch.indexes.f]
signal = "f"
function = "value"

[doe]
n = 16
"""
#: the files beside a batch study: its input template and its solver
BATCH_FILES = {"in.tpl": "u = {{ u }}\nmass = {{ mass:.3f }}\n", "solver.py": "print('done')\n"}


def _batch(old: str, new: str, template: str | None = None) -> tuple[str, dict[str, str]]:
    """The batch study with *old* replaced by *new*, and its files (the template replaced by *template*)."""
    assert old in BATCH, old
    return BATCH.replace(old, new, 1), {**BATCH_FILES, **({"in.tpl": template} if template is not None else {})}


def _nested_arrays(depth: int) -> str:
    return "[study]\nname = \"deep\"\nmodel = \"quarter_car\"\ndescription = " + "[" * depth + "]" * depth + "\n"


# (case, text or (text, files beside it), field named in the message, value or hint in the message)
CASES = [
    ("unknown top-level key", GOOD + "\n[serach]\nn = 3\n", "serach", "unknown key"),
    ("misspelt key gets a suggestion", GOOD.replace("seed = 1", "sed = 1"), "study.sed", "did you mean 'seed'"),
    ("misspelt variable key", GOOD.replace("lower = 0.0", "lowr = 0.0"), "variables.u.lowr",
     "did you mean 'lower'"),
    ("lower above upper", GOOD.replace("lower = 0.0\nupper = 2.0", "lower = 3.0\nupper = 2.0"), "variables.u",
     "lower (3) must be below upper (2)"),
    ("lower equals upper", GOOD.replace("lower = 0.0\nupper = 2.0", "lower = 2.0\nupper = 2.0"), "variables.u",
     "must be below upper"),
    ("wrong type", GOOD.replace("lower = 0.0", 'lower = "zero"'), "variables.u.lower", "'zero'"),
    ("unknown model", GOOD.replace('"python:counting_model:evaluate"', '"quater_car"'), "study.model",
     "did you mean 'quarter_car'"),
    ("python module missing", GOOD.replace("counting_model", "no_such_module"), "study.model",
     "no_such_module"),
    ("python attribute missing", GOOD.replace(":evaluate", ":nope"), "study.model", "'nope'"),
    ("one cross-validation fold", GOOD + "\n[fit]\nfolds = 1\n", "fit.folds", "nothing to train on"),
    ("weights all zero", GOOD + '\n[decide]\npick = "weights"\nweights = {f1 = 0.0, f2 = 0.0}\n', "decide",
     "weights are all zero"),
    ("negative weight", GOOD + '\n[decide]\npick = "weights"\nweights = {f1 = 1.0, f2 = -1.0}\n', "decide",
     "'f2': -1.0"),
    ("python module does not parse", (GOOD.replace("counting_model", "broken_model"),
                                      {"broken_model.py": "def evaluate(X:\n"}),
     "study.model", "broken_model.py, line 1: '(' was never closed"),
    ("python module with a NUL byte", (GOOD.replace("counting_model", "nul_model"), {"nul_model.py": "x = 1\0\n"}),
     "study.model", "nul_model.py: source code string cannot contain null bytes"),
    ("NaN bound", GOOD.replace("upper = 2.0", "upper = nan"), "variables.u.upper", "nan"),
    ("inf bound", GOOD.replace("upper = 2.0", "upper = inf"), "variables.u.upper", "inf"),
    ("missing field", GOOD.replace("upper = 2.0\n", ""), "variables.u.upper", "missing"),
    ("misspelt section", GOOD.replace('[study]\nname = "ok"\n', '[studyx]\nname = "ok"\n'), "studyx",
     "did you mean 'study'"),
    ("missing study section", GOOD.replace('[study]\nname = "ok"\nmodel = "python:counting_model:evaluate"\n'
                                           'seed = 1\n', ""), "study", "missing"),
    ("reference outside range", GOOD.replace("upper = 2.0", "upper = 2.0\nreference = 5.0"), "variables.u",
     "reference (5)"),
    ("n = 0", GOOD.replace("n = 16", "n = 0"), "doe.n", "0"),
    ("negative validation", GOOD.replace("n = 16", "n = 16\nvalidation = -4"), "doe.validation", "-4"),
    ("unknown doe method", GOOD.replace("n = 16", 'n = 16\nmethod = "grid"'), "doe.method", "'grid'"),
    ("unknown executor", GOOD + '\n[run]\nexecutor = "cloud"\n', "run.executor", "'cloud'"),
    ("zero timeout", GOOD + "\n[run]\ntimeout = 0\n", "run.timeout", "0"),
    ("bad scheduler address", GOOD + '\n[run]\nscheduler = "localhost"\n', "run.scheduler", "'localhost'"),
    ("duplicate condition", QUARTER + '\n[model]\nconditions = ["cleat_30", "cleat_30"]\n', "model",
     "'cleat_30' twice"),
    ("built-in: unknown condition", QUARTER + '\n[model]\nconditions = ["cleat_31"]\n', "model.conditions[0]",
     "did you mean 'cleat_30'"),
    ("objective on unknown index", GOOD + '\n[objectives]\n"a.f3" = {}\n', "objectives.a.f3",
     "did you mean 'a.f"),
    ("constraint without bounds", GOOD + '\n[constraints]\n"a.f1" = {}\n', "constraints.a.f1", "needs max"),
    ("constraint on a variable outside its range", GOOD + '\n[constraints]\nu = { max = -1.0 }\n',
     "constraints.u", "max = -1 leaves no design (at most an end of the range): the variable's range is 0 to 2"),
    ("constraint on a variable at the end of its range", GOOD + '\n[constraints]\nu = { min = 2.0 }\n',
     "constraints.u", "min = 2 leaves no design"),
    ("constraint min above max", GOOD + '\n[constraints]\n"a.f1" = { min = 2.0, max = 1.0 }\n',
     "constraints.a.f1", "min (2) must be below max (1)"),
    ("objective with sense and target", GOOD + '\n[objectives]\n"a.f1" = { sense = "min", target = 1.0 }\n',
     "objectives.a.f1", "either sense or target"),
    ("negative seed", GOOD.replace("seed = 1", "seed = -1"), "study.seed", "-1"),
    ("function model without indexes", GOOD.replace("[indexes.f1]\n[indexes.f2]\n", ""), "indexes",
     "needs [indexes.NAME]"),
    ("invalid TOML", GOOD.replace("lower = 0.0", "lower = = 0.0"), "", "not valid TOML"),
    ("bad variable name", GOOD.replace("[variables.u]", '[variables."u u"]'), "variables.u u", "pattern"),
    ("built-in: unknown variable", QUARTER.replace("spring_stiffness", "spring_stifness"),
     "variables.spring_stifness", "did you mean 'spring_stiffness'"),
    ("built-in: range outside admissible", QUARTER.replace("upper = 30.0", "upper = 3000.0"),
     "variables.spring_stiffness.upper", "3000"),
    ("built-in: wrong unit", QUARTER.replace('unit = "N/mm"', 'unit = "N/m"'), "variables.spring_stiffness.unit",
     "'N/m'"),
    ("built-in: a batch solver table", _batch('model = "batch"', 'model = "quarter_car"'), "model.batch",
     "quarter_car takes no [model.batch] (it would be ignored)"),
    ("built-in: negative road seed", QUARTER + "\n[model.parameters]\nroad_seed = -5\n", "model.parameters",
     "road_seed must be an integer >= 0, got -5"),
    ("built-in: unknown parameter", QUARTER + "\n[model.parameters]\nsprung_mas = 300.0\n",
     "model.parameters.sprung_mas", "did you mean 'sprung_mass'"),
    ("parameters of a Python model", GOOD.replace('conditions = ["a"]', 'conditions = ["a"]\nparameters = { x = 1.0 }'),
     "model.parameters", "takes no [model.parameters] (they would be ignored)"),
    # strict types: no text read as a number, no boolean as a number, no float as an integer
    ("text for a number", GOOD.replace("lower = 0.0", 'lower = "18"'), "variables.u.lower",
     "must be a number, got '18' (a text); write it without quotes"),
    ("boolean for a number", GOOD.replace("lower = 0.0", "lower = true"), "variables.u.lower",
     "must be a number, got True (a boolean)"),
    ("float for an integer", GOOD.replace("n = 16", "n = 16.0"), "doe.n", "must be an integer, got 16"),
    ("text for an integer", GOOD.replace("n = 16", 'n = "16"'), "doe.n", "write it without quotes"),
    ("boolean for an integer", GOOD.replace("seed = 1", "seed = true"), "study.seed", "(a boolean)"),
    ("text for a boolean", GOOD.replace("n = 16", 'n = 16\nscramble = "yes"'), "doe.scramble",
     "must be true or false, got 'yes'"),
    ("number for a text", GOOD.replace("seed = 1", "seed = 1\ndescription = 3"), "study.description",
     "must be a text, got 3"),
    ("number for a unit", GOOD.replace("upper = 2.0", "upper = 2.0\nunit = 5"), "variables.u.unit", "a text"),
    ("text for a list", GOOD.replace('conditions = ["a"]', 'conditions = "a"'), "model.conditions",
     "must be an array, got 'a'"),
    ("text for a timeout", GOOD + '\n[run]\ntimeout = "10"\n', "run.timeout", "without quotes"),
    ("text for workers", GOOD + '\n[run]\nworkers = "2"\n', "run.workers", "without quotes"),
    ("zero workers", GOOD + "\n[run]\nworkers = 0\n", "run.workers", "0"),
    ("boolean target", GOOD + '\n[objectives]\n"a.f1" = { target = true }\n', "objectives.a.f1.target",
     "a boolean"),
    ("text constraint", GOOD + '\n[constraints]\n"a.f1" = { max = "1" }\n', "constraints.a.f1.max",
     "without quotes"),
    ("float validation count", GOOD.replace("n = 16", "n = 16\nvalidation = 1.5"), "doe.validation",
     "an integer"),
    # every section's values, checked before anything runs
    ("empty study name", GOOD.replace('name = "ok"', 'name = ""'), "study.name", "at least 1 character"),
    ("study name with a space", GOOD.replace('name = "ok"', 'name = "o k"'), "study.name",
     "^[A-Za-z_][A-Za-z0-9_\\-]*$"),
    ("unknown index sense", GOOD.replace("[indexes.f1]", '[indexes.f1]\nsense = "minimise"'),
     "indexes.f1.sense", "'minimise'"),
    ("search n as a float", GOOD + "\n[search]\nn = 1.5\n", "search.n", "an integer"),
    ("unknown search method", GOOD + '\n[search]\nmethod = "grid"\n', "search.method", "'grid'"),
    ("zero verified designs", GOOD + "\n[verify]\nmax_designs = 0\n", "verify.max_designs", "0"),
    ("threshold above one", GOOD + "\n[reduce]\nthreshold = 1.5\n", "reduce.threshold", "1.5"),
    ("zero robustness tolerance", GOOD + "\n[robust]\ntolerance = 0\n", "robust.tolerance", "0"),
    ("unknown decision", GOOD + '\n[decide]\npick = "best"\n', "decide.pick", "'best'"),
    ("index pick without index", GOOD + '\n[decide]\npick = "index"\n', "decide", "needs index"),
    ("negative cloud", GOOD + "\n[report]\ncloud = -1\n", "report.cloud", "-1"),
    ("pair of one", GOOD + '\n[report]\npairs = [["a.f1"]]\n', "report.pairs.0.1", "missing"),
    ("negative infill budget", GOOD + "\n[infill]\nbudget = -1\n", "infill.budget", "-1"),
    ("infill stop above one", GOOD + "\n[infill.stop]\nhypervolume_gain = 2.0\n",
     "infill.stop.hypervolume_gain", "2"),
    ("too many folds", GOOD + "\n[fit]\nfolds = 50\n", "fit.folds", "50"),
    ("unknown surrogate kind", GOOD + '\n[fit]\nkinds = ["krigin"]\n', "fit.kinds.0", "'krigin'"),
    # [fit.params]: checked at validate, not after the simulation
    ("params of a kind not compared", GOOD + '\n[fit]\nkinds = ["linear"]\n[fit.params.kriging]\n'
     'kernel = "matern52"\n', "fit.params.kriging", "'kriging' is not in fit.kinds (linear)"),
    ("unknown surrogate parameter", GOOD + "\n[fit.params.linear]\nfoo = 1.0\n", "fit.params.linear.foo",
     "unknown parameter of the linear surrogate; parameters: ridge"),
    ("misspelt surrogate parameter", GOOD + "\n[fit.params.kriging]\nkernal = 'matern52'\n",
     "fit.params.kriging.kernal", "did you mean 'kernel'"),
    ("text for a surrogate number", GOOD + '\n[fit.params.linear]\nridge = "big"\n',
     "fit.params.linear.ridge", "must be float, got 'big'"),
    ("boolean for a surrogate integer", GOOD + "\n[fit.params.kriging]\nn_restarts = true\n",
     "fit.params.kriging.n_restarts", "must be int, got True"),
    ("unknown kernel", GOOD + '\n[fit.params.kriging]\nkernel = "gauss"\n', "fit.params.kriging",
     "kernel must be one of"),
    ("bad layer sizes", GOOD + "\n[fit.params.neural]\nhidden_layer_sizes = [0]\n", "fit.params.neural",
     "hidden_layer_sizes"),
    ("reversed kriging bounds", GOOD + "\n[fit.params.kriging]\nnugget_bounds = [0.1, 0.001]\n",
     "fit.params.kriging", "nugget_bounds must be (low, high) with 0 < low < high"),
    # nesting: one line, never a RecursionError
    ("arrays nested 5000 deep", _nested_arrays(5000), "", "nested"),
    ("arrays nested 40 deep", _nested_arrays(40), "study.description", "nested more than 32 levels"),
    # batch templates: every {{ opens a placeholder
    ("placeholder of two words", _batch("", "", "u = {{ two words }}\n"), "model.batch",
     "template in.tpl: line 1: '{{ two words }}' is not a placeholder"),
    ("unclosed placeholder", _batch("", "", "u = {{ u }}\nmass = {{ mass\n"), "model.batch",
     "line 2: '{{ mass' is not a placeholder"),
    ("undefined placeholder", _batch("", "", "u = {{ v }}\n"), "model.batch",
     "placeholder '{{ v }}' is not a design variable or a parameter of every condition; defined: condition, mass, u"),
    ("placeholder format", _batch("", "", "u = {{ u:x }}\n"), "model.batch", "has format 'x'"),
    ("bad placeholder in the command", _batch('"{{ u }}"]', '"{{ u u }}"]'), "model.batch",
     "command argument '{{ u u }}'"),
    ("error pattern not a regex", _batch('["ERROR"]', '["[unclosed"]'), "model.batch",
     "error pattern is not a regular expression"),
    ("text return code", _batch('timeout = 5.0', 'timeout = 5.0\nreturn_codes = ["0"]'),
     "model.batch.return_codes.0", "an integer"),
    ("text solver timeout", _batch('timeout = 5.0', 'timeout = "5"'), "model.batch.timeout", "without quotes"),
    ("unknown keep", _batch('timeout = 5.0', 'timeout = 5.0\nkeep = "some"'), "model.batch.keep", "'some'"),
    ("unknown output format", _batch('format = "key_value"', 'format = "xml"'), "model.batch.outputs.out.format",
     "'xml'"),
]


@pytest.mark.parametrize("case,text,field,hint", CASES, ids=[c[0] for c in CASES])
def test_bad_study_file_exits_2_with_one_line(study_dir, case, text, field, hint):
    path = study_dir / "study.toml"
    if isinstance(text, tuple):
        text, files = text
        for name, content in files.items():
            (study_dir / name).write_text(content)
    path.write_text(text)
    result = CliRunner().invoke(app, ["validate", str(path)])
    out = result.output.strip()
    assert result.exit_code == 2, out
    assert "Traceback" not in out
    assert len(out.splitlines()) == 1, out
    assert out.startswith(f"error: {path}"), out
    assert field in out, out
    if hint:
        assert hint in out, out


def test_a_model_module_in_its_own_declared_encoding_validates(study_dir):
    (study_dir / "latin_model.py").write_bytes(b"# -*- coding: latin-1 -*-\nlabel = '\xe9'\n\n"
                                               b"def evaluate(X, condition):\n    return X\n")
    path = study_dir / "study.toml"
    path.write_text(GOOD.replace("counting_model", "latin_model"))
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output


def test_at_least_sixty_cases():
    assert len(CASES) >= 60


def test_good_file_validates(study_dir):
    path = study_dir / "study.toml"
    path.write_text(GOOD)
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert "ok" in result.output


def test_surrogate_parameters_of_every_type_validate(study_dir):
    path = study_dir / "study.toml"
    path.write_text(GOOD + '\n[fit.params.kriging]\nkernel = "squared_exponential"\nnugget_bounds = [1e-10, 1e-3]\n'
                    "n_restarts = 1\noptimize = true\n[fit.params.neural]\nhidden_layer_sizes = [16, 16]\n"
                    'alpha = "auto"\n[fit.params.linear]\nridge = 1\n')
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output


def test_real_process_exit_code_and_stderr(study_dir):
    path = study_dir / "study.toml"
    path.write_text(GOOD.replace("lower = 0.0\nupper = 2.0", "lower = 300.0\nupper = 200.0"))
    proc = subprocess.run([sys.executable, "-m", "chassisopt.cli", "run", str(path)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.strip() == (f"error: {path}: variables.u: lower (300) must be below upper (200)"
                                   " - did you swap the bounds?")


def test_bad_cli_arguments_exit_2(study_dir):
    path = study_dir / "study.toml"
    path.write_text(GOOD)
    for args in (["run", str(path), "--executor", "cloud"], ["run", str(path), "--workers", "0"],
                 ["export", str(path), "--format", "xlsx"], ["init", "no_model", str(study_dir / "x")],
                 ["run", str(path), "--scheduler", "bad"], ["run", str(path), "--timeout", "inf"],
                 ["run", str(path), "--timeout", "nan"],
                 ["status", str(study_dir / "missing.toml")]):
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 2, (args, result.output)
        assert "Traceback" not in result.output


# -- what only a run finds: a model that exits, designs that all fail; warnings ------------------------
EXITING_MODEL = '''
import os, sys
import numpy as np

def evaluate(X, condition):
    if X[0, 0] > 1.5:
        sys.exit(5)
    if X[0, 0] < 0.5:
        os._exit(6)
    return np.column_stack([X[:, 0], X[:, 1]])
'''


def _run(study_dir, text: str, *extra: str):
    path = study_dir / "study.toml"
    path.write_text(text)
    return CliRunner().invoke(app, ["run", str(path), "--executor", "serial", "--until", "simulate", *extra])


def test_a_model_module_that_exits_on_import_is_one_line(study_dir):
    (study_dir / "exits_on_import.py").write_text("import sys\nsys.exit(3)\n\n\ndef evaluate(X):\n    return X\n")
    result = _run(study_dir, GOOD.replace("counting_model", "exits_on_import"))
    out = result.output.strip().splitlines()
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert out[-1].endswith("study.model: importing exits_on_import:evaluate called sys.exit(3); a model module "
                            "must not exit the interpreter"), out


@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_a_model_that_exits_the_interpreter_is_a_failed_row(study_dir, executor):
    from chassisopt import Study

    (study_dir / f"exiting_{executor}.py").write_text(EXITING_MODEL)
    path = study_dir / "study.toml"
    path.write_text(GOOD.replace("counting_model", f"exiting_{executor}").replace("n = 16", "n = 8\nvalidation = 0")
                    + f'\n[run]\nexecutor = "{executor}"\nbatch_size = 1\nworkers = 1\n')
    result = CliRunner().invoke(app, ["run", str(path), "--until", "simulate"])
    assert result.exit_code == 0, result.output
    study = Study.open(path)
    with study.store(readonly=True) as store:
        rows = {r.design: r for r in store.evaluations()}
        _, keys, X = store.designs()
    by_design = dict(zip(keys, X[:, 0]))
    messages = {("sys" if by_design[k] > 1.5 else "os" if by_design[k] < 0.5 else "ok"): r.message
                for k, r in rows.items()}
    assert set(messages) == {"sys", "os", "ok"}  # the Sobol designs reach all three ranges
    assert all(r.status == ("ok" if 0.5 <= by_design[k] <= 1.5 else "failed") for k, r in rows.items())
    assert messages["sys"] == "the model called sys.exit(5), which would end the run"
    assert messages["os"] == "the model called os._exit(6), which would end the run"


def test_all_designs_failed_is_its_own_message_with_exit_1(study_dir):
    (study_dir / "always_fails.py").write_text("def evaluate(X, condition):\n    raise RuntimeError('licence "
                                               "server unreachable')\n")
    path = study_dir / "study.toml"
    path.write_text(GOOD.replace("counting_model", "always_fails").replace("n = 16", "n = 4\nvalidation = 0"))
    result = CliRunner().invoke(app, ["run", str(path), "--executor", "serial"])
    lines = [ln for ln in result.output.splitlines() if ln.startswith("error:")]
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    assert len(lines) == 1 and lines[0].startswith("error: simulate: all 4 designs failed (none ran ok in every "
                                                   "condition); the first failure: design "), result.output
    assert lines[0].endswith("in a: failed: RuntimeError: licence server unreachable (at always_fails.py:2)"), lines


def test_n_not_a_power_of_two_is_a_warning_of_validate_and_run(study_dir):
    path = study_dir / "study.toml"
    path.write_text(GOOD.replace("n = 16", "n = 7\nvalidation = 0"))
    warning = (f"warning: {path}: doe.n = 7 is not a power of two: Sobol points keep their balance only at 2^m "
               "designs; use 4 or 8")
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exit_code == 0 and warning in result.output.splitlines(), result.output
    result = CliRunner().invoke(app, ["run", str(path), "--executor", "serial", "--until", "doe"])
    assert result.exit_code == 0 and warning in result.output.splitlines(), result.output
    path.write_text(GOOD)
    assert "warning" not in CliRunner().invoke(app, ["validate", str(path)]).output


def test_budgets_the_fit_cannot_use_are_warnings(study_dir):
    path = study_dir / "study.toml"
    path.write_text(GOOD.replace("n = 16", "n = 4\nvalidation = 0"))
    lines = CliRunner().invoke(app, ["validate", str(path)]).output.splitlines()
    assert f"warning: {path}: doe.validation = 0: the fit needs validation designs, so `run` will stop after the " \
           "simulation at the fit stage; set doe.validation = 100" in lines, lines
    assert f"warning: {path}: doe.n = 4 designs are too few for 2 variables (quadratic needs 6, neural needs 10); " \
           "those kinds will be left out of the comparison" in lines, lines


def test_an_output_path_that_cannot_be_written_is_one_line(study_dir):
    path = study_dir / "study.toml"
    assert _run(study_dir, GOOD).exit_code == 0  # something to export
    (study_dir / "taken").write_text("")
    for args, code, text in ((["export", str(path), "-o", str(study_dir)], 2, f"{study_dir}: Is a directory"),
                             (["report", str(path), "-o", str(study_dir / "taken")], 2, "taken: File exists"),
                             (["init", "quarter_car", str(study_dir / "taken" / "x")], 2, "Not a directory")):
        result = CliRunner().invoke(app, args)
        out = result.output.strip()
        assert result.exit_code == code, (args, out)
        assert "Traceback" not in out and len(out.splitlines()) == 1 and text in out, (args, out)
