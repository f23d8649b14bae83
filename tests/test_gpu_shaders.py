"""How the fragment shader is put together: ``//@include`` files, slots, and where a compile error points.

The include tests that compile need an OpenGL context (llvmpipe in CI) and fail, never skip,
without one; the pure text tests run anywhere.
"""

import numpy as np
import pytest

import volkit
from volkit import gpu
from volkit.gpu._renderer import _explain
from volkit.gpu._shaders import expand

FILES = {
    "a.glsl": "// a\n//@include b.glsl\nfloat a() { return b() + 1.0; }\n",
    "b.glsl": "// b\nfloat b() { return 2.0; }\n",
    "loop.glsl": "//@include loop2.glsl\n",
    "loop2.glsl": "//@include loop.glsl\n",
}


def test_includes_are_pasted_once_with_their_origins():
    text = "// main\n//@include a.glsl\n//@include b.glsl\nfloat c() { return a(); }\n"
    src, origins = expand(text, name="main", load=FILES.__getitem__)
    assert src.count("float b()") == 1 and src.count("float a()") == 1  # b.glsl twice: pasted once
    assert src.index("float b()") < src.index("float a()") < src.index("float c()")
    assert origins == {0: "main", 1: "a.glsl", 2: "b.glsl"}
    assert not any(line.startswith("//@") for line in src.splitlines())


def test_an_include_loop_is_an_error():
    with pytest.raises(volkit.VolkitError, match="include loop: loop.glsl -> loop2.glsl -> loop.glsl"):
        expand("//@include loop.glsl\n", load=FILES.__getitem__)
    with pytest.raises(volkit.VolkitError, match="no shader file 'nope.glsl'"):
        expand("//@include nope.glsl\n")


def _compile_error(ctx, text, load):
    src, origins = expand(text, name="main", load=load)
    vert = "#version 330 core\n" + gpu.glsl("fullscreen_vert.glsl")
    with pytest.raises(Exception) as info:
        ctx.program(vertex_shader=vert, fragment_shader=src)
    return _explain(str(info.value), origins)


@pytest.mark.gpu
def test_compile_errors_name_the_file_and_line_they_come_from(gpu_context):
    """An error in a nested include, or in the text after one, is reported at its own file's line."""
    ctx = gpu.get_context()
    head = "#version 330 core\nout vec4 c;\n//@include a.glsl\n"
    files = dict(FILES, **{"b.glsl": "// b\n// line 2\nfloat b() { return undefined_b; }\n"})
    with ctx:
        msg = _compile_error(ctx, head + "void main() { c = vec4(a()); }\n", files.__getitem__)
        assert "[b.glsl] line 3" in msg, msg
        ok = dict(FILES)
        # main's line 5, after the include of a.glsl (which pastes b.glsl inside it)
        msg = _compile_error(ctx, head + "void main() { c = vec4(a()); }\nfloat z = undefined_main;\n", ok.__getitem__)
        assert "[main] line 5" in msg, msg


@pytest.mark.gpu
def test_a_slot_may_include_a_shipped_file(gpu_context):
    """A user slot that is just an include of the shipped snippet renders the same image bit for bit."""
    scene = volkit.load_scene("blobs")
    a = gpu.render(scene, 16, 16, seed=1)
    b = gpu.render(scene, 16, 16, seed=1, slots={"composite": "//@include composite_front_to_back.glsl\n"})
    assert np.array_equal(a.radiance, b.radiance) and np.array_equal(a.transmittance, b.transmittance)


def test_every_line_maps_back_to_its_file_and_line():
    """Follow the #line directives through a full shader: each line is the named file's line of that number."""
    snippets = gpu.Renderer.snippets("nearest", "pre")
    src, origins = gpu.assemble(snippets, "front_to_back", defines=("VOLKIT_SKIP_EMPTY",))
    texts = {0: gpu.glsl("raymarch.glsl")}
    for number, label in origins.items():
        if label.startswith("slot 'march' ("):  # the marcher's file, named by the dispatch table
            texts[number] = gpu.glsl(label[len("slot 'march' ("):-1])
        elif label.startswith("slot "):
            texts[number] = snippets[label.split("'")[1]]
        elif number:
            texts[number] = gpu.glsl(label)
    block = line = None
    checked = set()
    for text in src.splitlines():
        if text.startswith("#line "):
            n = int(text.split()[1])
            block, line = n // 1000, n % 1000
            continue
        if block is not None:
            original = texts[block].splitlines()[line - 1]
            if original.startswith("//@"):  # a directive's place holds the comment naming what was pasted
                assert text.startswith("// ---- ") and original.split()[-1] in text, (origins[block], line, text)
            else:
                assert original == text, (origins[block], line, text)
            checked.add(block)
            line += 1
    assert checked == set(origins)  # the template, every slot and every included file
