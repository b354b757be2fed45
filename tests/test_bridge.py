"""The paper's three-span bridge: calibration, modes, track tables, configuration checks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from limenv.bridge import BoxSectionConfig, BridgeConfig, PierConfig, build_bridge


@pytest.fixture(scope="module")
def bridge():
    return build_bridge(BridgeConfig())


def first(model, label: str) -> float:
    return float(model.frequencies_hz[model.mode_labels.index(label)])


def test_paper_frequencies(bridge):
    # paper Sec. 3.3: first vertical 3.16 Hz, first lateral 3.05 Hz
    assert first(bridge, "vertical") == pytest.approx(3.16, rel=5e-3)
    assert first(bridge, "lateral") == pytest.approx(3.05, rel=5e-3)
    assert bridge.n_modes == 40
    assert np.all(np.diff(bridge.frequencies_hz) >= 0.0)
    assert {"vertical", "lateral", "torsion"} <= set(bridge.mode_labels[:12])


def test_calibrated_girder_stiffness_matches_beam_theory(bridge):
    # a simply supported span: EI = m (2 f1 L^2 / pi)^2; the pier tops yield a little,
    # so the frame needs a slightly stiffer girder than rigid supports would
    sec = bridge.section
    EI = bridge.calibration["girder_elastic_modulus_Pa"] * sec.I_y
    m = bridge.mass_per_length["total"]
    EI_beam = m * (2 * 3.16 * 29.9**2 / np.pi) ** 2
    assert 1.0 <= EI / EI_beam < 1.02


def test_lateral_mode_is_pier_sway(bridge):
    # the girder alone is far stiffer laterally: f = (pi / 2 L^2) sqrt(E I_z / m)
    E = bridge.calibration["girder_elastic_modulus_Pa"]
    f_girder = np.pi / (2 * 29.9**2) * np.sqrt(E * bridge.section.I_z
                                               / bridge.mass_per_length["total"])
    assert f_girder > 3 * first(bridge, "lateral")
    assert 1.0 < bridge.calibration["pier_width_m"] < 5.0


def test_modes_are_mass_normalized(bridge):
    phi = bridge.mode_shapes
    np.testing.assert_allclose(phi.T @ bridge.mass_matrix @ phi, np.eye(bridge.n_modes),
                               atol=1e-9)
    np.testing.assert_allclose(phi.T @ bridge.stiffness_matrix @ phi, np.diag(bridge.omega**2),
                               rtol=1e-9, atol=1e-6 * bridge.omega[-1] ** 2)


def test_track_table_exact_at_nodes(bridge):
    e, h4 = bridge.track_eccentricity, bridge.rail_height
    table = bridge.track_table
    for span in range(bridge.n_spans):
        for i, x in enumerate(bridge.node_x[span]):
            # evaluate the element on this span's side of a support node
            xe = x + 1e-12 if i == 0 else x - 1e-12 if i == len(bridge.node_x[span]) - 1 else x
            Y, dY, th, Z, dZ = bridge.node_shapes[span, i]
            val = table.evaluate(xe)
            np.testing.assert_allclose(val[0], Y - h4 * th, atol=1e-9)
            np.testing.assert_allclose(val[1], th, atol=1e-9)
            np.testing.assert_allclose(val[2], Z + e * th, atol=1e-9)
            centre = bridge.centre_basis
            k = min(int(xe // table.element_length), centre.shape[0] - 1)
            s = xe - k * table.element_length
            slope = np.einsum("cpf,p,fn->cn", centre[k], [0.0, 1.0, 2 * s, 3 * s * s],
                              bridge.mode_shapes)
            np.testing.assert_allclose(slope[0], dY, atol=1e-9)
            np.testing.assert_allclose(slope[2], dZ, atol=1e-9)


def test_track_table_continuity(bridge):
    table = bridge.track_table
    le = table.element_length
    scale = np.abs(table.coef[..., 0]).max()
    for k in range(1, table.coef.shape[0]):
        x = k * le
        left, right = table.evaluate(x - 1e-9), table.evaluate(x + 1e-9)
        np.testing.assert_allclose(left, right, atol=1e-6 * scale)  # C0 everywhere
    # inside a span the girder axis is C1 (Hermite): compare slopes across interior nodes
    n_e = bridge.node_x.shape[1] - 1
    for k in range(1, table.coef.shape[0]):
        if k % n_e == 0:
            continue  # support: simply supported spans meet with a kink
        x = k * le
        d_left = bridge.track_interpolation(x - 1e-9, 1) @ bridge.mode_shapes
        d_right = bridge.track_interpolation(x + 1e-9, 1) @ bridge.mode_shapes
        # lateral at the rail and vertical at the track carry the element-wise linear twist;
        # remove it to compare the girder axis slopes
        th_l = bridge.track_interpolation(x - 1e-9, 1)[1] @ bridge.mode_shapes
        th_r = bridge.track_interpolation(x + 1e-9, 1)[1] @ bridge.mode_shapes
        e, h4 = bridge.track_eccentricity, bridge.rail_height
        np.testing.assert_allclose(d_left[0] + h4 * th_l, d_right[0] + h4 * th_r, atol=1e-6)
        np.testing.assert_allclose(d_left[2] - e * th_l, d_right[2] - e * th_r, atol=1e-6)


def test_table_derivatives_match_finite_differences(bridge):
    table = bridge.track_table
    x, h = 41.3, 1e-4
    fd1 = (table.evaluate(x + h) - table.evaluate(x - h)) / (2 * h)
    fd2 = (table.evaluate(x + h) - 2 * table.evaluate(x) + table.evaluate(x - h)) / h**2
    np.testing.assert_allclose(table.evaluate(x, 1), fd1, atol=1e-7)
    np.testing.assert_allclose(table.evaluate(x, 2), fd2, atol=1e-4)
    assert not np.any(table.evaluate(-1.0)) and not np.any(table.evaluate(bridge.length + 1.0))


def test_midspan_shapes(bridge):
    n_e = bridge.node_x.shape[1] - 1
    np.testing.assert_allclose(bridge.midspan_x, [14.95, 44.85, 74.75])
    for span in range(bridge.n_spans):
        node = bridge.node_shapes[span, n_e // 2]
        np.testing.assert_allclose(bridge.midspan_shapes[span, 0], node[0], atol=1e-12)
        np.testing.assert_allclose(bridge.midspan_shapes[span, 1], node[3], atol=1e-12)
    # the first vertical mode moves the decks vertically, not laterally
    n = bridge.mode_labels.index("vertical")
    assert np.abs(bridge.midspan_shapes[:, 1, n]).max() > 1e3 * np.abs(
        bridge.midspan_shapes[:, 0, n]).max()


def test_modal_damping(bridge):
    np.testing.assert_allclose(bridge.modal_damping, 2 * 0.02 * bridge.omega)
    cfg = BridgeConfig(damping_model="rayleigh")
    ray = build_bridge(cfg)
    n = ray.mode_labels.index("vertical")
    assert ray.damping_ratio[n] == pytest.approx(0.02)
    assert ray.damping_ratio[-1] == pytest.approx(0.02)
    assert np.all(ray.damping_ratio[n + 1:-1] < 0.02)
    np.testing.assert_allclose(ray.frequencies_hz, bridge.frequencies_hz)


def test_summary_keys(bridge):
    s = bridge.summary(12)
    assert len(s["modes"]) == 12
    assert set(s["section"]) >= {"area_m2", "I_y_m4", "I_z_m4", "J_m4"}
    assert set(s["calibration"]) >= {"girder_elastic_modulus_Pa", "pier_width_m"}


@pytest.mark.parametrize(("make", "field"), [
    (lambda: BridgeConfig(span_length=0.0), "span_length"),
    (lambda: BridgeConfig(span_length=-3.0), "span_length"),
    (lambda: BridgeConfig(n_modes=0), "n_modes"),
    (lambda: BridgeConfig(n_modes=10_000), "n_modes"),
    (lambda: BridgeConfig(damping_ratio=-0.01), "damping_ratio"),
    (lambda: BridgeConfig(damping_model="viscous"), "damping_model"),
    (lambda: BridgeConfig(elements_per_span=0), "elements_per_span"),
    (lambda: BoxSectionConfig(height=0.0), "section.height"),
    (lambda: BoxSectionConfig(web_thickness=-0.1), "section.web_thickness"),
    (lambda: BoxSectionConfig(top_thickness=1.0, bottom_thickness=1.0), "top_thickness"),
    (lambda: PierConfig(height=0.0), "pier.height"),
    (lambda: replace(BridgeConfig(), target_lateral_hz=-1.0), "target_lateral_hz"),
])
def test_bad_config_names_the_field(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def test_unreachable_target_is_reported():
    with pytest.raises(ValueError, match="target_lateral_hz"):
        build_bridge(BridgeConfig(target_lateral_hz=300.0))
