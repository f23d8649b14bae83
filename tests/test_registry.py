"""The one registry of stage names (volkit.registry) and the typed stage values (marcher and field specs).

Every list of stage names in volkit is derived from the registry; these tests check the derived lists
against it and that the values replacing the former function attributes behave as plain values.
"""

import dataclasses

import numpy as np
import pytest

import volkit
from volkit import VolkitError, registry
from volkit import accel as A
from volkit import iso, light


def test_every_entry_resolves_and_names_an_existing_glsl_file():
    from volkit import gpu

    shipped = set(gpu.glsl_files())
    for e in registry.ENTRIES:
        obj = e.load()
        assert callable(obj), e
        assert e.glsl is None or e.glsl in shipped, e
        if e.factory and e.kind == "march":
            assert getattr(obj, "kind", None) == e.name, e  # a spec class carries its registry name


def test_unknown_names_say_the_valid_ones_and_the_closest():
    with pytest.raises(VolkitError, match=r"unknown marcher 'front_to_bak' \(did you mean 'front_to_back'\?\); choose one of "
                                          r"front_to_back, left_riemann"):
        registry.get("march", "front_to_bak")
    with pytest.raises(VolkitError, match=r"unknown reconstruction filter 'cubic'; choose one of nearest, trilinear, catmull_rom"):
        volkit.render(volkit.load_scene("constant"), 2, 2, reconstruct="cubic")
    with pytest.raises(VolkitError, match=r"marcher 'adaptive' takes parameters: build it with volkit.accel.Adaptive"):
        registry.get("march", "adaptive")
    with pytest.raises(VolkitError, match="unknown stage kind"):
        registry.names("marcher")


def test_legacy_tables_are_views_of_the_registry():
    from volkit import classify, march, post, reconstruct
    from volkit.acquire import GENERATORS

    assert list(reconstruct.FILTERS) == ["nearest", "trilinear", "catmull_rom"]
    assert reconstruct.FILTERS["trilinear"] is reconstruct.trilinear
    assert list(march.MARCHERS) == ["front_to_back", "left_riemann", "trapezoid", "closed_form",
                                    "mip", "minip", "average", "drr"]
    assert dict(classify.CLASSIFIERS) == {"post": classify.post, "pre": classify.pre,
                                          "preintegrated": volkit.preintegrate.preintegrated,
                                          "post2d": classify.post2d,
                                          "labels": volkit.labels.labels}
    assert set(post.POSTS) == {"srgb", "reinhard", "clamp", "gamma", "linear"}
    assert set(GENERATORS) == set(registry.names("generator"))
    assert GENERATORS["shepp_logan"] is volkit.acquire.shepp_logan


def test_command_line_choices_and_explorer_buttons_come_from_the_registry():
    from volkit.cli import build_parser
    from volkit.gpu import MARCH_RULES
    from volkit.gpu import explore

    parser = build_parser()
    render = parser._subparsers._group_actions[0].choices["render"]
    opts = {a.dest: a.choices for a in render._actions if a.choices}
    assert tuple(opts["reconstruct"]) == registry.names("reconstruct")
    assert tuple(opts["classify"]) == registry.names("classify")
    # render and explore take the same marchers: those a name alone builds (plain, or a factory with a preset)
    assert tuple(opts["march"]) == ("auto",) + registry.selectable("march", gpu=True)
    explore_cmd = parser._subparsers._group_actions[0].choices["explore"]
    assert tuple(a.choices for a in explore_cmd._actions if a.dest == "march")[0] == tuple(opts["march"])
    assert explore.MARCHERS == ("front_to_back", "adaptive", "stored_steps", "mip", "drr")  # the explorer's buttons
    # the GPU engine's plain marchers are exactly the registry's plain marchers with a GLSL twin
    assert set(MARCH_RULES) == set(registry.names("march", gpu=True, factory=False))


def test_marcher_specs_are_frozen_typed_values():
    a = A.adaptive(power=1, max_factor=4)
    assert a == A.Adaptive(1.0, 4.0, 8) and a.kind == "adaptive" and registry.kind_of(a) == "adaptive"
    assert a.__name__ == "adaptive(power=1, max_factor=4)"
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.power = 2.0
    scene = volkit.load_scene("blobs")
    s = A.stored_steps(A.StepGrid(scene, tau_max=0.1, brick=4))
    assert s.kind == "stored_steps" and not s.jitters and s.max_factor == 4.0
    i = iso.raycast_isosurface(0.5, light_dir=(0, 0, -1))
    assert i.kind == "isosurface" and i.level == 0.5 and i.light_dir == (0.0, 0.0, -1.0) and i.default_hit
    assert registry.kind_of("front_to_back") is None and registry.kind_of(volkit.march.front_to_back) is None
    with pytest.raises(VolkitError, match="max_factor must be >= 1"):
        A.StoredSteps(s.grid, 0.5)


def test_the_gpu_path_trace_pass_is_a_typed_value():
    """The GPU path tracer's pass (formerly a dict) is a frozen spec registered as march 'path_trace'."""
    from volkit import montecarlo as MC

    first = np.zeros((2, 3), dtype=int)
    p = MC.PathTracePass(spp=8, max_bounces=4, seed=1, sigma_max=2.0, budget=100, first=first)
    assert registry.kind_of(p) == "path_trace" and registry.entry("march", "path_trace").glsl == "march_path.glsl"
    assert p == MC.PathTracePass(8, 4, 1, 2.0, 100, np.ones((2, 3)))  # compared by its parameters, not `first`
    assert p.__name__ == "path_trace(spp=8, max_bounces=4)" and not p.jitters
    first[0, 0] = 5  # the pass holds its own read-only copy
    assert p.first[0, 0] == 0 and not p.first.flags.writeable
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.spp = 2
    with pytest.raises(VolkitError, match="sigma_max must be a positive"):
        MC.PathTracePass(8, 4, 1, -1.0, 100, first)
    with pytest.raises(VolkitError, match="spp must be >= 1"):
        MC.PathTracePass(0, 4, 1, 1.0, 100, first)
    with pytest.raises(VolkitError, match="first must be a"):
        MC.PathTracePass(8, 4, 1, 1.0, 100, np.zeros(3))
    with pytest.raises(VolkitError, match="on the CPU call volkit.montecarlo.path_trace"):
        p(None, None, None, None, None, 0.1, (0, 0, 0))


def test_the_explorer_presets_build_the_former_defaults():
    scene = volkit.load_scene("blobs")
    assert registry.build("march", "adaptive", scene) == A.adaptive(power=1.0, max_factor=4.0)
    stored = registry.build("march", "stored_steps", scene, "pre")
    assert stored.grid.tau_max == 0.05 and stored.max_factor == 4.0 and stored.grid.brick == 8
    assert registry.build("march", "front_to_back", scene) is volkit.march.front_to_back


def test_lit_field_and_phase_are_values():
    scene = volkit.load_scene("smoke_lit")
    hg = light.henyey_greenstein(0.3)
    assert hg == light.HenyeyGreenstein(0.3) and hg.g == 0.3
    cos = np.linspace(-1, 1, 5)
    # the closed form of Henyey-Greenstein
    assert np.allclose(hg(cos), (1 - 0.09) / (4 * np.pi * (1 + 0.09 - 0.6 * cos) ** 1.5), rtol=1e-15, atol=0)
    base = lambda p: volkit.classify.post(scene.volume, scene.transfer, p, volkit.reconstruct.trilinear)  # noqa: E731
    lit = light.lit_field(base, scene.transfer, scene.lights, *scene.volume.bounds, phase=hg)
    assert isinstance(lit, light.LitField) and lit.needs_direction and lit.base is base and lit.phase is hg
    assert lit.lights == tuple(scene.lights)


def test_scene_file_light_types_come_from_the_registry():
    assert registry.names("light") == ("point", "directional", "ambient", "spot", "projective")
    lt = light.parse_light({"type": "point", "position": [0, 0, 1]})
    assert isinstance(lt, light.PointLight) and lt.kind == "point"
    spot = light.parse_light({"type": "spot", "position": [0, 0, 1], "outer_angle": 25})
    assert isinstance(spot, light.SpotLight) and spot.outer_angle == 25.0
    with pytest.raises(VolkitError, match=r"type must be one of \['ambient', 'directional', 'point', 'projective', 'spot'\]"):
        light.parse_light({"type": "sun"})


def test_the_engine_lookup_by_name():
    assert registry.engine("cpu") is volkit._cpu
    with pytest.raises(VolkitError, match=r"unknown backend 'gpv' \(did you mean 'gpu'\?\)"):
        registry.engine("gpv")
