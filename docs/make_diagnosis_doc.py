"""Regenerate docs/diagnosis.md and its figures: ``python docs/make_diagnosis_doc.py``."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

from morbench.diagnosis import demo_names, diagnose, load_csv, load_demo

DOCS = Path(__file__).parent
FIG = DOCS / "figures"
ROOT = DOCS.parent
ARM = DOCS.parent.parent / "shared" / "data" / "daisy-robot-arm.csv"


def _f(v):
    return "n/a" if v is None else f"{v:.1f}"


DISTORTION_SECTION = """\
## Noise or nonlinear distortion: three levels

`compare` reports three levels, overall and in every band, each as a ceiling in dB (output power
over the level's power): `bla_ceiling_db`, what any linear model can reach (the best-linear
floor below); `noise_ceiling_db`, the measurement noise alone; and between them the nonlinear
distortion (`nonlinear_distortion_db`: output over distortion power; `distortion_over_noise_db`:
how far the best-linear floor lies above the noise, 0 dB when there is none). `limited_by` is
`nonlinear distortion` when the distortion power exceeds the noise power (the floor more than 3
dB above the noise), and `levels_verdict` says it in a sentence, with the method.

How the noise is estimated (`noise_ceiling_method`, `morbench.diagnosis.distortion`):

- `periodic`: the input repeats (a period of at least 8 samples found twice or more in the
  record with a mismatch below -30 dB of its variance, or claimed with `--periods P`). A
  periodic input gives a periodic steady state for any time-invariant system, linear or not, so
  what changes from period to period is noise: its sample variance over the periods (Pintelon
  and Schoukens, *System Identification: A Frequency Domain Approach*, ch. 2-3), the first
  period dropped as a transient when there are three or more. Several records of one multisine:
  `morbench compare A.csv B.csv ... --model M --periods P` (Python:
  `morbench.diagnosis.distortion.realizations_levels`, `apply_realizations`) is Pintelon and
  Schoukens' robust BLA: noise from the period variance, distortion from the
  realization-to-realization spread of G_BLA, with its standard deviation per line. On one
  periodic record the BLA is the FIR floor below, which is optimistic: its N/8 taps can follow
  one realization's distortion on the excited lines (a multisine through a static cubic, 6
  seeds: 11.6 +/- 3.1 dB of distortion over the noise from one 6-period record, 18.6 +/- 1.9 dB
  from 6 realizations x 4 periods, whose linear twin shows 0.02 dB).
- `nonlinear`: otherwise the best-linear target is refitted by a polynomial NFIR: u (the BLA's
  taps) plus u^2, u^3, y(k-1)^2 and y(k-1)^3, each with 8 lags directly, through the BLA's FIR
  and through the compared model's linear part (a parallel Wiener-Hammerstein basis with fixed
  linear blocks; y(k)'s own noise never enters its regressor). The terms are kept only when they
  lower the two-fold cross-validated residual (fit on one half, predict the other, both ways);
  the noise is then their residual, scaled by N/(N - p). A nonlinearity this basis cannot follow
  stays counted as noise, and the verdict says so ("No nonlinear distortion found ... the noise
  ceiling is a lower bound").

- `linear`: below 512 samples, or when asked (`--noise-method linear`): the noise is the
  best-linear floor.

`--periods P` that the input does not bear out (not P equal periods, or periods shorter than 8
samples) and `--noise-method nonlinear` on fewer than 512 samples are refused in one line (exit
2). `failing` still compares the residual with the best-linear floor: a band fails when a linear
correction could still lower it.

Measured (`tests/diagnosis/test_diag_distortion.py`; Monte Carlo in
`results/diagnosis_distortion.md`, written by `morbench results`): a Duffing oscillator
(solve_ivp, Gaussian input, 40 dB SNR) gets a noise ceiling of 39.8 / 39.7 dB for k3 = 0.3 /
1.0, and
a best-linear ceiling within 0.2 dB of an output-error linear fit; linear systems (lsim, 30 and
40 dB) report 0.0 dB of distortion; a 6-period multisine gives the noise from the period
variance within 0.3 dB and separates a static cubic (11.6 dB of distortion over the noise). compare
at 1e5 samples costs 1.9 s more than with the best-linear floor alone
(`benchmarks/test_bench_distortion.py`).

Where it does not reach: the shipped `duffing` demo (k3 = 3, a linear model at -7 dB) is beyond
the basis: its noise ceiling comes out 16.5 dB for a true 34 dB (the distortion is still found,
11.9 dB over the noise). On the cascaded-tanks record (`../shared/data`, square-root outflow and
overflow) no polynomial term generalizes from one half to the other (the halves cover different
levels and cubic terms extrapolate badly): the verdict is "No nonlinear distortion found", with
the lower-bound caveat.
"""


LOOP_SECTION = """## The loop end to end: diagnose --iterate

```sh
morbench diagnose DATA.csv --model M.json --iterate --save final.json --report DIR --json
```

Each step runs diagnose on the current model: every catalogue effect that applies is fitted
as an augmentation with *all* parameters free (linear part, the effects already in, the new
one, free initial state), ranked by BIC; the best significant one (the rule above, and
plausible: an output offset that trades off against the initial state, R^2 >= 0.999 of its
column on the free response, or that exceeds the data's range is not significant, and the
evidence says so) is added, the new model is compared with the data (SER overall and per band
against compare's noise ceiling), and the loop repeats. It stops when nothing is significant
or the SER is within 0.5 dB of the noise ceiling. When only a linear model one order higher
beats the best effect (an anonymous pole can stand in for two effects at once: lag and
saturation), the effect is added *tentatively* and kept only if the next step finds a
significant effect on top of it. When the answer is the order-higher model, `advice` is the
`morbench fit` command that works (`--stable` when the plain AWLS fit is unstable). JSON:
`steps[]` with kind, params +/- standard errors, evidence, BIC, SER overall and per band with
the noise ceiling, the model spec and what was rejected and why; `stopped`, `stop_reason`,
`advice`, the final `model` (`--save`). `--plot`/`--report` add the figures (SER per band at
each step against the noise ceiling; residual spectrum before and after). Several effects by
hand: `--add offset,cubic_stiffness` (one joint fit). Python: `morbench.diagnosis.iterate`
(or `diagnose(..., iterate=True)`).

**Significance under correlated residuals.** The BIC assumes white residuals, and real ones are
coloured, so `N` samples overstate the information. Every BIC difference is therefore taken on
an effective sample size, `N_eff = N / tau`, from the candidate's own residual
(`morbench.diagnosis.significance`). `tau` is the larger of `1 + 2 sum rho_k` (the spectrum at
zero: smooth regressors) and `1 + 2 sum rho_k^2` (regressors shaped like the residual, which also
covers a narrow-band residual). Both use Sokal's automatic window. On a white residual `tau` is
1, and the rule is the plain one. Each step reports `n_eff` and `delta_bic_eff` beside the
plain `delta_bic`.

**A validation record.** `--validate VAL.csv` (same columns) scores every step on a record
no fit saw, with a free initial state. The loop stops when the validation SER does not rise:
that step is undone, and `stopped` is `"validation stopped improving"`. Each step's
`validation` block holds its SER there; `validation.undone` names the step that did not carry
over.

**Long records.** On more than 1e5 samples, each step ranks the candidates on the window of
5e4 samples with the largest input variance. The winner is refitted and scored on the whole
record (the rule of `diagnose`, `morbench.diagnosis.longrecord`). `long_record` in the JSON,
and the first line of the text, say so, and each step's `ranked_on` gives the window's numbers.

Measured (`morbench results` -> `results/diagnosis_iterate.md`; records made by scipy, not by
morbench's simulator):
"""

CATALOGUE_SECTION = """## Catalogue: the screened effects

Four effects of item 3 (`coulomb_friction`, `backlash`, `sensor_lag`, `wiener`) are in the
default ranking behind a *screen*: the default `diagnose` and `--iterate` fit one only where it
applies (`applies(model)`) and its evidence points to it (`screen(ev, model)`, a class method
of the effect); a kind named in `kinds=[...]` is always fitted. A screened-out kind is listed
with `"screened": true` and its reason (`not tried: ...`), and `--iterate` shows that reason
among what it rejected.

The usual screen (`Evidence.points_to`) weighs *signatures*: each effect's `signature(ev)` is
the residual it would leave in the linear model (the linear model's response to the part of
y^3 or y^2 not linear in y for the springs; to sign(y') for friction; to the part of u lost
in the play for backlash, or clipped or dead-zoned for saturation and deadzone; to u^2 and u^3
for the Hammerstein map; the refit output's own curvature, *not* filtered, for the Wiener map).
Both residual and signature are first cleared of the linear directions (a constant, the
refit's output and its first two derivatives: what an offset, a gain, a delay or a lag leaves).
A screened effect is fitted when its signature explains at least 0.2 % of what is left (20/N on
records shorter than 10000 samples) and at least half of what the best rival signature
explains. So friction is tried where the residual follows sign(y') more than y^3, a Wiener map
where the residual is a static function of the model's output more than a filtered one, and
backlash where it has the play's memory, which no static input map has. `sensor_lag` (and,
beside a restoring force, the actuator `lag`) is tried where the residual follows the output's
derivatives (`Evidence.lag_like`); `resonance` beside a restoring force where the residual
spectrum has a narrow peak; `hammerstein` and the springs beside a restoring force, a lag or a
mode through `points_to` (on a linear model they are tried as before).

Measured with the *default* catalogue, on records made by scipy where the effect is the only
hidden one (1 % noise), each ranked first: friction `fc` = 0.5018 +/- 0.0009 for 0.5
(1200 samples, `solve_ivp` with events), backlash `width` = 0.2501 for 0.25 (`dlsim`), the Wiener
map within 5 % in L2 (saturating and concave, `lsim`), the sensor lag's pole 5.99 for 6 beside a
cubic spring (`solve_ivp`, three states). On clean records of linear 1st-, 2nd- and 3rd-order
plants (three seeds each) nothing is significant and the screened kinds are screened out
(tests/diagnosis/test_diag_screens.py); the three iterate records above find the same effects.

- **`coulomb_friction`** (Coulomb plus viscous friction,
  `morbench/diagnosis/effects/friction.py`): `y'' + a1 y' + a0 y + rho(y) + fc sign(y') = b0 u`,
  the viscous part being the model's `a1`; one parameter `fc` >= 0 (force per unit mass, units of
  `b0 u`). The mass sticks when its velocity reaches zero while the net spring and input force is
  at most `fc`, and breaks away when it exceeds it (Karnopp). Simulated event-aware, without
  smoothing (`morbench/diagnosis/stickslip.py`): every velocity sign change is located by
  bisection inside the Runge-Kutta substep and every break-away solved exactly; within 1e-6 of
  the output peak of `solve_ivp` (DOP853, rtol 1e-10, terminal events) under ZOH and FOH, with
  and without a cubic spring. Applies to a second-order mechanical model b0/(s^2 + a1 s + a0)
  only (a first-order model is refused: one line, exit 2) and combines with the stiffness
  effects, offset, delay, the static input maps, backlash, an actuator lag, a parallel mode and a
  sensor lag (`morbench.diagnosis.simulate.friction_response`: the lag's force exact inside each
  substep, the sensor a passive state, the mode superposed; within 1e-6 of `solve_ivp` on the
  full state with events, tests/diagnosis/test_diag_compose.py). Evidence: the residual against
  the linear model's response to sign(y') of the smoothed measured output (a low first guess of
  `fc`: the fit is started from it, half, twice and zero). Measured
  (tests/diagnosis/test_diag_friction.py, 1200 samples of stick-slip made by `solve_ivp`, 1 %
  noise): ranked first, `fc` = 0.5018 +/- 0.0009 for 0.5.
- **`wiener`** (a static output map of unknown shape, `morbench/diagnosis/effects/maps.py`, the
  mirror of `hammerstein`): `y = g(y_lin) + shift`, `g` monotone piecewise linear through five
  knots over the linear refit's output range (or the measured one: both are started, the
  cheaper is iterated), four positive slopes with geometric mean 1, through the centre knot;
  `shift` is the output's constant (so `offset` is not combined with it), solved inside the fit.
  The inner problem (numerator, free initial state, shift) is solved by least squares on the
  inverse-mapped output and three Gauss-Newton steps on the output error; `compare` estimates
  x0 on the inverse-mapped output. Exact: the map acts on the exact sampled linear output
  (within 1e-6 of `solve_ivp` under ZOH and FOH). After a restoring force it maps the
  oscillator's output, every parameter (the shift too) iterated. The
  fitted shape is named as for `hammerstein` (saturating, deadzone-like, concave /
  square-root-like, convex, asymmetric). Measured (tests/diagnosis/test_diag_wiener.py, 3000
  samples from `scipy.signal.lsim`, 1 % noise): ranked first; a saturating map is named
  "saturating", its shape within 4.4 % in L2 (output 3.3 %); a concave one "concave
  (square-root-like)", 1.1 % (output 0.9 %). Knots are over the linear part's output, whose
  gain and level trade off with them, so the shape is compared up to that affine change of its
  input.

- **`backlash`** (play in the input path, `morbench/diagnosis/effects/backlash.py`): the
  driven side follows the drive only when pushed at either end of a gap of half-width `width`
  (input units), at rest before the record. A map with memory: under ZOH the held samples give
  `v[k] = clip(v[k-1], u[k] - width, u[k] + width)` exactly; under FOH the drive is linear inside
  a sample and the driven side bends once where contact is taken up; that kink is integrated
  exactly like a static map's (the effect's `input_kinks` hook). Within 4e-9 of the output peak
  of `solve_ivp` fed with the play of the continuous drive (4000 points per sample); the played
  samples alone, interpolated, miss it by 3 % under FOH. It acts after the static input maps
  (a saturating amplifier drives a gear with play: the static map first; their kinks and the
  play's are found together) and combines with a restoring force and friction (the kinks are
  Runge-Kutta knots). Evidence: the residual against the linear model's
  response to the part of u lost in the play, scanned over widths. Measured
  (tests/diagnosis/test_diag_backlash.py, 3000 samples by `scipy.signal.dlsim`, 1 % noise):
  ranked first, `width` = 0.2501 +/- 0.0001 for 0.25.
"""

EFFECT_SECTION = """## Writing an effect

An effect is one class (`morbench.diagnosis.effects.base.Effect`) and one registry line
(`morbench/diagnosis/effects/__init__.py`), or, from another package, an entry point in the
group `morbench.effects`. The class holds its parameters (`names`, `nl`: those iterated,
`log_params`, `bounds`), its place in the signal path (`place`: input, delay, actuator,
restoring, parallel, sensor, output; the simulator's hook for it: `input_map` for a static input
map, `input_kinks` for an input map with memory (backlash), `restoring` and `coulomb` for
a restoring or friction force, `output_map`/`output_inverse` for an output map), its
evidence test (`evidence(ev)`: a sentence and starting values, from the linear refit's
residual `ev.e`, the data `ev.u`, `ev.y`, the measured/modelled frequency response ratio
`ev.ratio` at `ev.w`, `ev.filt` (the linear model's response to a signal) and `ev.corr`)
and its applicability (`applies(model)`: None or why not).
The external example, tested like the external reducer (tests/fixtures/thirdparty_effect,
tests/diagnosis/test_diag_effect_plugin.py):

```python
from morbench.diagnosis.effects.base import Effect

class InputCubic(Effect):
    \"\"\"Static input map u + c3 u^3; evidence: the residual against the filtered u^3.\"\"\"
    kind = "input_cubic"
    summary = "cubic input characteristic u + c3 u^3"
    place = "input"
    rank = 5
    names = ("c3",)
    nl = ("c3",)

    def input_map(self, u):
        return u + self.params["c3"] * u**3

    @classmethod
    def evidence(cls, ev):
        r, c = ev.corr(ev.filt(ev.u**3))
        return (f"residual correlates with the filtered u^3 (r = {r:.2f})",
                [{"input_cubic": {"c3": c}}, {"input_cubic": {"c3": 0.0}}])
```

```toml
[project.entry-points."morbench.effects"]
input_cubic = "mb_effect:InputCubic"
```
"""


def _demo_run() -> tuple[dict, dict, dict]:
    """Diagnose the f18_actuator demo with a lag added; its figures copied to docs/figures."""
    FIG.mkdir(exist_ok=True)
    data, model, meta = load_demo("f18_actuator")
    with tempfile.TemporaryDirectory() as tmp:
        saved = Path(tmp) / "after.json"
        res = diagnose(data, model, add=["lag"], save=saved, plot=tmp)
        for stage in ("baseline", "after"):
            for p in sorted((Path(tmp) / stage).glob("*.png")):
                shutil.copy(p, FIG / f"diagnosis_{stage}_{p.name}")
        spec = json.loads(saved.read_text())
    return res, spec, meta


def _diagnose_lines(res: dict, meta: dict) -> list[str]:
    """Sections 1-2: compare (where it fails) and diagnose (the ranked candidates)."""
    b = res["baseline"]
    lines = [
        "# Diagnosis: compare, diagnose, add",
        "",
        "<!-- generated by docs/make_diagnosis_doc.py; do not edit -->",
        "",
        f"Demo `f18_actuator`: {meta['title']} ({meta['noise_percent']} % noise, "
        f"{meta['input']}). The model is Shen's appendix A pitch channel without the actuator.",
        "",
        "## 1. compare: where it fails",
        "",
        "```sh",
        "morbench compare cases/demos/f18_actuator.csv "
        "--model cases/demos/f18_actuator.model.json --plot DIR --json",
        "```",
        "",
        f"SER {_f(b['ser_db'])} dB, fit {_f(b['fit_percent'])} %, x0 = "
        f"{[round(v, 4) for v in b['x0']]} ({b['x0_method']}); residual white: "
        f"{b['whiteness']['white']} (Ljung-Box p = {b['whiteness']['p_value']:.2g}).",
        "",
        "![overlay](figures/diagnosis_baseline_overlay.png)",
        "![bands](figures/diagnosis_baseline_bands.png)",
        "![spectrum](figures/diagnosis_baseline_spectrum.png)",
        "![correlations](figures/diagnosis_baseline_correlations.png)",
        "",
        "## 2. diagnose: which effect is missing",
        "",
        f"Criterion: {res['criterion']}. Significant: {res['significance_rule']}.",
        "",
        "| rank | kind | BIC | SER dB | gain vs refit dB | significant | evidence |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, c in enumerate([c for c in res["candidates"] if c["applicable"]], 1):
        lines.append(f"| {i} | {c['kind']} | {c['bic']:.0f} | {_f(c['ser_db'])} | "
                     f"{_f(c['gain_db'])} | {c['significant']} | {c['evidence']} |")
    return lines


def _add_lines(res: dict) -> list[str]:
    """Section 3: the linear refit, the verdict and the error per band before and after."""
    lines: list[str] = []
    lr = res["linear_refit"]
    lines += [
        "",
        f"Linear refit (same order): SER {_f(lr['same_order']['ser_db'])} dB, BIC "
        f"{lr['same_order']['bic']:.0f}; one order higher: "
        f"{_f(lr['order_plus_one']['ser_db'])} dB, BIC {lr['order_plus_one']['bic']:.0f}.",
        "",
        f"Verdict: {res['verdict']}",
        "",
        "## 3. add: watch the error fall",
        "",
        "```sh",
        "morbench diagnose cases/demos/f18_actuator.csv --model "
        "cases/demos/f18_actuator.model.json --add lag --save after.json --json",
        "```",
        "",
        "| band [rad/s] | before dB | linear refit dB | after dB | change dB |",
        "|---|---|---|---|---|",
    ]
    for row in res["before_after"]:
        band = row["band"] if isinstance(row["band"], str) else \
            f"{row['band'][0]:.3g}-{row['band'][1]:.3g}"
        lines.append(f"| {band} | {_f(row['before_db'])} | {_f(row['linear_refit_db'])} | "
                     f"{_f(row['after_db'])} | {_f(row['change_db'])} |")
    return lines


def _demos_lines(spec: dict) -> list[str]:
    """The saved model and every shipped demo, diagnosed under ZOH and under FOH."""
    lines: list[str] = []
    lines += ["", "Saved model (accepted by `--model`):", "", "```json",
              json.dumps(spec, indent=2), "```", "",
              "![after](figures/diagnosis_after_bands.png)",
              "![after spectrum](figures/diagnosis_after_spectrum.png)", "",
              "## Every shipped demo, simulated under ZOH and under FOH", "",
              "Each demo exists twice (`cases/demos/NAME.csv`: input held between samples; "
              "`cases/demos/foh/NAME.csv`: linear between samples; same input and noise), and "
              "each file declares its hold (`# intersample: ...`). The main parameter is the "
              "hidden effect's (+/- its standard error from the joint fit).", "",
              "| demo | hidden (truth) | hold | top 3 (BIC) | main parameter | "
              "SER as given -> after dB |", "|---|---|---|---|---|---|"]
    for name in demo_names():
        for hold in ("zoh", "foh"):
            d, m, mt = load_demo(name, hold)
            r = diagnose(d, m, add=[mt["hidden"]] if mt["hidden"] else None)
            ok = [c for c in r["candidates"] if c["applicable"]]
            top = ", ".join(f"{c['kind']} ({c['bic']:.0f})" for c in ok[:3])
            after = _f(r["after"]["ser_db"]) if "after" in r else "(nothing added)"
            par = ""
            truth = ", ".join(f"{k} {v:g}" for k, v in mt["truth"].items())
            c0 = ok[0]
            if mt["hidden"] and c0["kind"] == mt["hidden"]:
                k = next(iter(mt["truth"]))
                k = "output" if k == "input" else k
                sd = c0["uncertainty"].get(k)
                par = f"{k} = {c0['params'][k]:.4g}" + (f" +/- {sd:.2g}" if sd else "")
            lines.append(f"| {name} | {mt['hidden']} ({truth}) | {hold} | {top} | {par} | "
                         f"{_f(r['baseline']['ser_db'])} -> {after} |")
    return lines


def _robot_arm_lines() -> list[str]:
    """Real data: the DaISy robot arm (when the shared data folder is there)."""
    lines: list[str] = []
    lines += ["", "## Real data: DaISy flexible robot arm", ""]
    if ARM.is_file():
        d = load_csv(ARM, dt=1.0)
        m = {"num": [0.1], "den": [1.0, 0.5, 0.1]}
        r = diagnose(d, m)
        c = r["candidates"][0]
        lines += [
            "`../shared/data/daisy-robot-arm.csv` (not committed). Its sampling interval is not "
            "given, so dt = 1 is *assumed*: frequencies are in rad/sample. A rigid second-order "
            f"model 0.1/(s^2 + 0.5 s + 0.1) scores {_f(r['baseline']['ser_db'])} dB and fails in "
            f"every octave; the refit reaches {_f(r['linear_refit']['same_order']['ser_db'])} dB. "
            f"diagnose ranks `{c['kind']}` first: {c['evidence']}; fitted omega = "
            f"{c['params'].get('omega', float('nan')):.3g} rad/sample, zeta = "
            f"{c['params'].get('zeta', float('nan')):.3g}, SER {_f(c['ser_db'])} dB — the "
            "lightly damped flexible mode the DaISy description announces.",
        ]
    else:
        lines.append("(the shared data folder was absent when this page was generated)")
    return lines


def _sections_lines() -> list[str]:
    """The fixed sections and the loop's results (results/diagnosis_iterate.md)."""
    lines: list[str] = []
    lines += ["", *DISTORTION_SECTION.splitlines(), ""]
    lines += [*LOOP_SECTION.splitlines(), ""]
    it = ROOT / "results" / "diagnosis_iterate.md"
    if it.exists():  # written by `morbench results`
        body = it.read_text(encoding="utf-8").splitlines()
        lines += ["### " + ln[3:] if ln.startswith("## ") else ln
                  for ln in body[4:] if not ln.startswith("![")]
        lines += ["![iterate bands](../results/figures/iterate_bands.png)",
                  "![iterate spectrum](../results/figures/iterate_spectrum.png)", ""]
    lines += [*CATALOGUE_SECTION.splitlines(), ""]
    lines += [*EFFECT_SECTION.splitlines(), ""]
    return lines


def _limits_lines() -> list[str]:
    """The limits section."""
    lines: list[str] = []
    lines += ["## Limits", "",
              "- The best-linear floor is the smaller residual of an N/8-tap FIR fit of u -> y "
              "and of "
              "the compared model plus an N/8-tap FIR correction of its residual "
              "(`morbench.diagnosis.compare.noise_floor`); below 128 samples it is not "
              "estimated, and when halving the taps moves it by more than 1 dB the ceiling is "
              "reported as a lower bound. In the lowest octave it can be overestimated, so "
              "`failing` is conservative there.",
              "- x0 is estimated by least squares on the free response, not by Shen's "
              "appendix C observer (same estimate on noise-free data).",
              "- An input bias and an output bias are indistinguishable with a free initial "
              "state (stable model); `offset` is fitted as an output bias and reports the "
              "equivalent input bias.",
              '- The restoring-force effects (`quadratic_stiffness`, `cubic_stiffness`) need a '
              'model b0/(s^2 + a1 s + a0); they combine with offset, delay, the static input '
              'maps (the Hammerstein map too), an actuator lag, a parallel mode and a sensor '
              'lag, all fitted jointly (`morbench.diagnosis.simulate.mechanical_realization`: '
              'the lag starts at the force holding the initial position, the mode at rest, the '
              'sensor at the output; within 1e-6 of the output peak of `solve_ivp` under ZOH '
              'and FOH, tests/diagnosis/test_diag_simulate.py), with Coulomb friction, '
              'backlash and the Wiener map too (tests/diagnosis/test_diag_compose.py: each '
              'combination within 1e-6 of `solve_ivp` under ZOH and FOH, and two hidden '
              'effects fitted jointly within 5 %: friction + sensor lag, friction + actuator '
              'lag, friction + a parallel mode, friction + backlash, cubic + backlash, '
              'saturation + backlash, cubic + Wiener saturation). A '
              'restoring force on a higher-order base is not offered: it is a force on a mass, '
              "and the higher-order parts a real machine adds around the mass (the actuator's "
              'lag, a flexible mode, the sensor) are places of their own. State-side physics of '
              'another kind has effects of its own: `sqrt_outflow` (a Torricelli cascade of 1-3 '
              'stores) and `overflow` (level caps), with their own simulator and fitter '
              '(`morbench.diagnosis.tanksim`, `tankfit`); they combine only with each other '
              '(on the real cascaded tanks, added by hand, validation 20.13 -> 23.26 dB; the '
              'loop does not reach them by itself: [realdata.md](realdata.md)).',
              '- Refusals that stay: `wiener` with `offset` (the map holds the constant itself), '
              '`sensor_lag` on a linear model (below), the restoring forces and friction on a '
              'model that is not b0/(s^2 + a1 s + a0).',
              '- `sensor_lag` exists only beside a restoring force (on a linear model a sensor '
              'and an actuator lag give the same output: `lag` stands for both). Fits of three '
              'or more states (a spring with a lag, a mode or a sensor) run a numba-compiled '
              'exponential integrator whose substep the spring alone sets, however fast the lag '
              '(`morbench.diagnosis.simulate.restoring_response`); they cost more than a linear '
              'fit all the same, which is why they are screened.',
              "- Intersample behaviour, exact simulation and what was left open: "
              "[intersample.md](intersample.md).", ""]
    return lines


def main() -> None:
    """Write docs/diagnosis.md: the steps above, in order."""
    res, spec, meta = _demo_run()
    lines = _diagnose_lines(res, meta)
    lines += _add_lines(res)
    lines += _demos_lines(spec)
    lines += _robot_arm_lines()
    lines += _sections_lines()
    lines += _limits_lines()
    (DOCS / "diagnosis.md").write_text("\n".join(lines), encoding="utf-8")


if __name__ == "__main__":
    main()
