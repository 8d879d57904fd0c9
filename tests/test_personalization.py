"""Rubber-sheet personalization (Camara et al., IROS 2025): Table I, Eq. 3-6, fit, TOML, SI."""

from __future__ import annotations

import itertools
import json
import math
import warnings

import numpy as np
import pytest

from safety_filter.exceptions import ConfigError, DomainWarning, InvalidInputError
from safety_filter.proxemics import GOLDEN_RATIO
from safety_filter.proxemics.personalization import (
    PAPER_DOMAIN,
    RubberSheet,
    bearing_to_theta,
    comfortable_stop_distance,
    design_matrix,
    r_squared,
    rmse,
    select_model,
    table_rows,
    term_names,
)
from safety_filter.types import Person


def test_table_has_every_row_of_table_i():
    assert len(table_rows()) == 12
    for features, group in table_rows():
        row = RubberSheet.from_table(features, group)
        assert len(row.coefficients) == len(term_names(features))
        assert row.rmse > 0 and -1 < row.r2 < 1


def test_term_order_is_polynomial_features_degree_2():
    # scikit-learn PolynomialFeatures(degree=2): 1, x1, x2, x3, x1^2, x1x2, x1x3, x2^2, x2x3, x3^2.
    assert term_names(("theta", "height", "age")) == [
        "1",
        "theta",
        "height",
        "age",
        "theta^2",
        "theta*height",
        "theta*age",
        "height^2",
        "height*age",
        "age^2",
    ]
    x = design_matrix([2.0, 3.0, 5.0])
    assert x.tolist() == [1, 2, 3, 5, 4, 6, 10, 9, 15, 25]


def test_eq3_theta_whole():
    # Eq. 3: R = 53.87230 - 0.1124 theta + 4.46e-4 theta^2.
    # theta = 90: 53.8723 - 10.116 + 3.6126 = 47.3689 cm; theta = 0: 53.8723 cm;
    # theta = 225: 53.8723 - 25.29 + 22.57875 = 51.16105 cm.
    row = RubberSheet.from_table(("theta",), "whole")
    assert row.predict(theta=90.0) == pytest.approx(47.3689, abs=1e-9)
    assert row.predict(theta=0.0) == pytest.approx(53.8723, abs=1e-9)
    np.testing.assert_allclose(row.predict(theta=np.array([0.0, 225.0])), [53.8723, 51.16105])
    assert (row.rmse, row.r2) == (27.79, -0.0373)


def test_eq4_theta_height_whole():
    # Eq. 4 at theta = 90 deg, height = 170 cm:
    # -3212.73 - 0.4901*90 + 38.185*170 + 3.6e-4*8100 + 2.3e-3*90*170 - 0.111*28900
    # = -3212.73 - 44.109 + 6491.45 + 2.916 + 35.19 - 3207.9 = 64.817 cm.
    row = RubberSheet.from_table(("theta", "height"), "whole")
    assert row.predict(theta=90.0, height=170.0) == pytest.approx(64.817, abs=1e-9)
    # Vectorised: broadcast a column of angles against a row of heights.
    grid = row.predict(theta=np.array([[0.0], [90.0]]), height=np.array([160.0, 170.0, 180.0]))
    assert grid.shape == (2, 3)
    assert grid[1, 1] == pytest.approx(64.817)


def test_theta_height_female_and_male_hand_values():
    # female: -2783.62 - 0.4496*90 + 32.023*165 + 1.4e-4*8100 + 2.23e-3*90*165 - 0.08959*27225
    # = -2783.62 - 40.464 + 5283.795 + 1.134 + 33.1155 - 2439.08775 = 54.87275 cm
    female = RubberSheet.from_table(("theta", "height"), "female")
    assert female.predict(theta=90, height=165) == pytest.approx(54.87275, abs=1e-9)
    # male: 8451.94 - 0.356*90 - 93.43*178 + 3.8e-4*8100 + 1.5e-3*90*178 + 0.259*31684
    # = 8451.94 - 32.04 - 16630.54 + 3.078 + 24.03 + 8206.156 = 22.624 cm
    male = RubberSheet.from_table(("theta", "height"), "male")
    assert male.predict(theta=90, height=178) == pytest.approx(22.624, abs=1e-9)


def test_other_term_orders_give_implausible_distances():
    # The stated order gives tens of cm on the study's population (height 171.75 cm mean); the
    # swapped order of the two-feature row (height first) gives nonsense.
    row = RubberSheet.from_table(("theta", "height"), "whole")
    c = np.asarray(row.coefficients)
    theta, height = 90.0, 171.75
    stated = design_matrix([theta, height]) @ c
    swapped = design_matrix([height, theta]) @ c
    assert 10 < stated < 150
    assert not 10 < swapped < 150


@pytest.mark.parametrize(("features", "group"), table_rows())
def test_usable_rows_stay_in_tens_of_cm(features, group):
    row = RubberSheet.from_table(features, group)
    axes = [np.linspace(*PAPER_DOMAIN[name], 9) for name in features]
    values = np.array(
        [row.predict(**dict(zip(features, p, strict=True))) for p in itertools.product(*axes)]
    )
    if row.usable:
        assert 20 < np.median(values) < 150
        assert np.mean((values > 15) & (values < 260)) > 0.95
    else:
        # Not selected: negative R^2 (worse than a constant) or implausible swings.
        assert row.r2 <= 0 or row.implausible_fraction > 0.05


def test_missing_row_lists_the_available_ones():
    with pytest.raises(ConfigError) as info:
        RubberSheet.from_table(("theta", "height", "age"), "whole")
    assert "theta+height+age/female" in str(info.value)
    with pytest.raises(ConfigError):
        RubberSheet.from_table(("theta",), "children")


def test_domain_clamps_and_warns_or_raises():
    row = RubberSheet.from_table(("theta", "height"), "whole")
    with pytest.warns(DomainWarning, match="height"):
        low = row.predict(theta=90, height=120)
    assert low == pytest.approx(row.predict(theta=90, height=155))
    with pytest.raises(InvalidInputError) as info:
        row.predict(theta=300, height=170, strict=True)
    assert info.value.field == "theta"
    with pytest.raises(InvalidInputError) as info:
        row.predict(theta=math.nan, height=170)
    assert info.value.field == "theta"
    with pytest.raises(InvalidInputError):
        row.predict(theta=90)  # height missing
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        row.predict(theta=np.array([-45, 225]), height=np.array([155, 187]))  # edges: no warning


def test_bearing_convention():
    # theta = 90 deg + bearing; 0 rad ahead -> 90, +pi/2 (person's left) -> 180, right -> 0.
    assert bearing_to_theta(0.0) == 90.0
    assert bearing_to_theta(math.pi / 2) == pytest.approx(180.0)
    assert bearing_to_theta(-math.pi / 2) == pytest.approx(0.0)
    assert bearing_to_theta(-3 * math.pi / 4) == pytest.approx(-45.0)
    assert bearing_to_theta(2 * math.pi) == pytest.approx(90.0)  # wrapped
    with pytest.raises(InvalidInputError):
        bearing_to_theta(math.inf)


def test_predict_for_person_in_metres():
    person = Person(1, (0.0, 0.0), height_cm=170.0)
    row = RubberSheet.from_table(("theta", "height"), "whole")
    assert row.predict_for(person, 0.0) == pytest.approx(0.64817)
    with pytest.raises(InvalidInputError) as info:
        row.predict_for(Person(2, (0.0, 0.0)), 0.0)
    assert info.value.field == "Person.height_cm"


def test_select_model_choices():
    def chosen(**attributes):
        row = select_model(Person(1, (0.0, 0.0), **attributes))
        return None if row is None else (row.features, row.group)

    assert chosen() is None
    assert chosen(gender="female") is None  # theta-only rows have R^2 < 0
    assert chosen(age=30) is None  # theta+age whole has R^2 < 0
    assert chosen(height_cm=170) == (("theta", "height"), "whole")
    assert chosen(height_cm=165, age=25, gender="female") == (("theta", "height", "age"), "female")
    assert chosen(height_cm=165, gender="female") == (("theta", "height"), "female")
    # Male rows with age are implausible with the printed coefficients: theta+height is used.
    assert chosen(height_cm=180, age=30, gender="male") == (("theta", "height"), "male")
    assert chosen(height_cm=180, age=30) == (("theta", "height"), "whole")


def test_comfortable_stop_distance():
    d_safety = 0.45
    # No attributes: the middle of the physical-interaction zone, 0.45 * (1 + phi) / 2 = 0.5890...
    plain = Person(1, (0.0, 0.0))
    expected = d_safety * (1 + GOLDEN_RATIO) / 2
    assert comfortable_stop_distance(plain, 0.0, d_safety) == pytest.approx(expected)
    # With a height: the rubber sheet, 0.64817 m at 170 cm straight ahead.
    tall = Person(2, (0.0, 0.0), height_cm=170.0)
    assert comfortable_stop_distance(tall, 0.0, d_safety) == pytest.approx(0.64817)
    # Never below d_safety + margin: a fast person raises d_safety above the prediction.
    assert comfortable_stop_distance(tall, 0.0, 1.2, margin=0.1) == pytest.approx(1.3)
    # The male theta+height row predicts 22.6 cm at 178 cm: floored at 0.45 + 0.05.
    male = Person(3, (0.0, 0.0), height_cm=178.0, gender="male")
    assert comfortable_stop_distance(male, 0.0, d_safety) == pytest.approx(0.5)
    # An explicit model overrides the selection.
    row = RubberSheet.from_table(("theta",), "whole")
    assert comfortable_stop_distance(plain, 0.0, 0.2, model=row) == pytest.approx(0.473689)
    for bad in ({"d_safety": -0.1}, {"d_safety": math.nan}):
        with pytest.raises(InvalidInputError):
            comfortable_stop_distance(plain, 0.0, **bad)
    with pytest.raises(InvalidInputError):
        comfortable_stop_distance(plain, math.nan, d_safety)


def _synthetic(features, coefficients, n, noise, seed):
    rng = np.random.default_rng(seed)
    columns = {name: rng.uniform(*PAPER_DOMAIN[name], n) for name in features}
    distance = design_matrix([columns[name] for name in features]) @ np.asarray(coefficients)
    columns["distance"] = distance + rng.normal(0.0, noise, n)
    return columns


@pytest.mark.parametrize(
    ("features", "group"), [(("theta", "height"), "whole"), (("theta", "height", "age"), "female")]
)
def test_fit_recovers_known_coefficients(features, group):
    truth = RubberSheet.from_table(features, group).coefficients
    samples = _synthetic(features, truth, 400, 0.0, seed=1)
    fitted, report = RubberSheet.fit(samples, features)
    # The polynomial is recovered: predictions agree everywhere in the domain.
    probe = _synthetic(features, truth, 50, 0.0, seed=2)
    predicted = design_matrix([probe[name] for name in features]) @ np.asarray(fitted.coefficients)
    np.testing.assert_allclose(predicted, probe["distance"], atol=1e-6)
    np.testing.assert_allclose(fitted.coefficients, truth, rtol=1e-5, atol=1e-7)
    assert (report.n_train, report.n_test) == (280, 120)  # 70/30, test = ceil(0.3 n)
    assert report.test_rmse < 1e-6


def test_fit_metrics_with_noise():
    features = ("theta", "height")
    truth = RubberSheet.from_table(features, "whole").coefficients
    samples = _synthetic(features, truth, 300, 5.0, seed=3)
    fitted, report = RubberSheet.fit(samples, features, group="lab", seed=4)
    assert report.train_rmse == pytest.approx(5.0, rel=0.15)
    assert report.test_rmse == pytest.approx(5.0, rel=0.25)
    assert fitted.rmse == report.test_rmse and fitted.r2 == report.test_r2
    assert fitted.group == "lab"
    assert fitted.domain["height"][0] >= 155 and fitted.domain["height"][1] <= 187


def test_metrics_eq5_eq6():
    # y = (1, 2, 3), y_hat = (1, 2, 4): RMSE = sqrt(1/3); R^2 = 1 - 1/2 = 0.5.
    assert rmse([1, 2, 3], [1, 2, 4]) == pytest.approx(math.sqrt(1 / 3))
    assert r_squared([1, 2, 3], [1, 2, 4]) == pytest.approx(0.5)


def test_fit_rejects_bad_samples():
    samples = _synthetic(("theta",), (50.0, -0.1, 4e-4), 20, 0.0, seed=0)
    with pytest.raises(InvalidInputError) as info:
        RubberSheet.fit({**samples, "theta": np.full(20, np.nan)}, ("theta",))
    assert info.value.field == "theta"
    with pytest.raises(InvalidInputError) as info:
        RubberSheet.fit(samples, ("theta", "height"))
    assert info.value.field == "height"
    with pytest.raises(InvalidInputError):
        RubberSheet.fit({"theta": [1, 2], "distance": [3, 4]}, ("theta",))  # too few
    with pytest.raises(InvalidInputError):
        RubberSheet.fit(samples, ("theta",), test_fraction=1.0)
    with pytest.raises(ConfigError):
        RubberSheet.fit(samples, ("weight",))


def test_toml_round_trip(tmp_path):
    features = ("theta", "height")
    samples = _synthetic(
        features, RubberSheet.from_table(features, "male").coefficients, 60, 2.0, 5
    )
    fitted, _ = RubberSheet.fit(samples, features, group='lab "B"\nroom\t2\\\x01')
    path = tmp_path / "row.toml"
    fitted.save(path)
    loaded = RubberSheet.load(path)
    assert loaded == fitted
    for row in (RubberSheet.from_table(("theta",), "female"),):
        row.save(path)
        assert RubberSheet.load(path) == row


def test_toml_errors(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("features = [\n")
    with pytest.raises(ConfigError):
        RubberSheet.load(path)
    path.write_text('features = ["theta"]\ncoefficients = [1.0, 2.0]\n')
    with pytest.raises(ConfigError, match="3 coefficients"):
        RubberSheet.load(path)
    path.write_text('features = ["theta"]\ncoefficients = [1.0, 2.0, 3.0]\nextra = 1\n')
    with pytest.raises(ConfigError, match="extra"):
        RubberSheet.load(path)
    with pytest.raises(ConfigError):
        RubberSheet.load(tmp_path / "missing.toml")
    for text in (
        'features = ["theta"]\ncoefficients = ["a", 2.0, 3.0]\n',
        'features = "theta"\ncoefficients = [1.0, 2.0, 3.0]\n',
        'features = ["theta"]\ncoefficients = [1.0, 2.0, 3.0]\nrmse_cm = "low"\n',
        'features = ["theta"]\ncoefficients = [1.0, 2.0, 3.0]\n[domain]\ntheta = [1.0]\n',
        'features = ["theta"]\ncoefficients = [1.0, 2.0, 3.0]\n[domain]\nage = [19, 53]\n',
        'features = ["theta"]\ncoefficients = [1.0, 2.0, nan]\n',
    ):
        path.write_text(text)
        with pytest.raises(ConfigError):
            RubberSheet.load(path)


def _write_csv(path, rows, header="theta_deg,height_cm,age,gender,distance_cm"):
    path.write_text(header + "\n" + "\n".join(",".join(str(v) for v in row) for row in rows) + "\n")


def test_cli_fit_predict_table(tmp_path, capsys):
    from safety_filter.cli import main

    truth = RubberSheet.from_table(("theta", "height"), "whole")
    rng = np.random.default_rng(7)
    rows = []
    for i in range(60):
        theta, height = (
            float(rng.choice([-45, 0, 45, 90, 135, 180, 225])),
            float(rng.uniform(155, 187)),
        )
        gender = "female" if i % 2 else "male"
        rows.append((theta, height, 30, gender, truth.predict(theta=theta, height=height)))
    data = tmp_path / "stops.csv"
    _write_csv(data, rows)
    out = tmp_path / "row.toml"
    argv = [
        "personalize",
        "fit",
        str(data),
        "--features",
        "theta,height",
        "--out",
        str(out),
        "--json",
    ]
    assert main(argv) == 0
    body = json.loads(capsys.readouterr().out)
    assert body["report"]["n_train"] == 42 and body["report"]["n_test"] == 18
    assert body["report"]["test_rmse"] < 1e-6
    np.testing.assert_allclose(body["row"]["coefficients"], truth.coefficients, rtol=1e-5)
    assert RubberSheet.load(out).features == ("theta", "height")
    # Only the female rows: 30 samples -> 21 train / 9 test.
    assert (
        main(["personalize", "fit", str(data), "--features", "theta,height", "--group", "female"])
        == 0
    )
    text = capsys.readouterr().out
    assert "train: n=21" in text and "test:  n=9" in text and "theta*height" in text
    # Predict from the saved row and from Table I.
    assert (
        main(["personalize", "predict", "--row", str(out), "--theta", "90", "--height", "170"]) == 0
    )
    assert "64.8 cm" in capsys.readouterr().out
    argv = ["personalize", "predict", "--features", "theta", "--theta", "90", "--json"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["distance_cm"] == pytest.approx(47.3689)
    argv = ["personalize", "predict", "--features", "theta", "--theta", "300"]
    assert main(argv) == 0
    assert "warning: theta outside the validity domain" in capsys.readouterr().err
    assert main([*argv, "--strict"]) == 2
    assert "--theta: outside the validity domain" in capsys.readouterr().err
    assert main(["personalize", "table"]) == 0
    table = capsys.readouterr().out
    assert table.count("\n") == 14
    # rows whose predictions go negative say so
    assert "-797..5234 cm" in table and "81% of its domain; not auto-selected" in table


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("theta_deg,distance_cm\n90,50\n", "missing column"),
        ("theta_deg,height_cm,distance_cm\n90,abc,50\n", ":2: height_cm is not a number"),
        ("theta_deg,height_cm,distance_cm\n90,nan,50\n", "must be finite"),
        ("theta_deg,height_cm,distance_cm\n", "no data rows"),
    ],
)
def test_cli_fit_malformed_file_exits_2(tmp_path, capsys, content, message):
    from safety_filter.cli import main

    data = tmp_path / "bad.csv"
    data.write_text(content)
    assert main(["personalize", "fit", str(data), "--features", "theta,height"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_cli_errors_exit_2(tmp_path, capsys):
    from safety_filter.cli import main

    assert main(["personalize", "fit", str(tmp_path / "none.csv"), "--features", "theta"]) == 2
    assert main(["personalize", "fit", str(tmp_path / "none.csv"), "--features", "weight"]) == 2
    assert main(["personalize", "predict", "--features", "theta,height", "--theta", "90"]) == 2
    assert main(["personalize", "predict", "--theta", "90"]) == 2
    data = tmp_path / "g.csv"
    _write_csv(data, [(90, 170, 30, "robot", 50)])
    assert main(["personalize", "fit", str(data), "--features", "theta", "--group", "male"]) == 2
    assert "gender" in capsys.readouterr().err
