"""The sandboxed worker: imports one student file and runs its functions on request.

Started by :class:`volkit.course.sandbox.SandboxPool` in isolated mode
(``python -I -c BOOT VOLKIT_PARENT RFD WFD PATH``, see :func:`volkit.course.sandbox.worker_command`) with
resource limits set, in a private folder that holds only the student's file ``PATH``.
Everything it sends back is plain data (see :mod:`volkit.course._codec`).
"""

from __future__ import annotations

import os
import re
import sys
import traceback


def glsl_module(path):
    """A GLSL exercise: the worker compiles and runs the student's shader slot (a hang or crash stays here)."""
    import types

    source = path.read_text()

    def gpu_render(scene, width, height, slot, kwargs):
        from volkit import gpu
        from volkit.course.impl import glsl_snippet

        img = gpu.render(scene, width, height, slots={slot: glsl_snippet(source)}, **kwargs)
        return {"radiance": img.radiance, "transmittance": img.transmittance, "samples": img.samples, "depth": img.depth}

    return types.SimpleNamespace(gpu_render=gpu_render)


#: True while the student's code runs (its import, a call the tests make): a guarded reference then refuses.
STUDENT = {"running": False}


def forbid_references(names, path):
    """Replace the volkit references ``names`` (dotted) with guards wherever volkit's modules bind them.

    While the student's code runs (``STUDENT["running"]``) a guard raises "Exercise NN: re-implement X, don't
    call volkit's X", however it was reached: called, imported under the exercise's name, wrapped in a
    ``functools.partial``, or through another volkit function. Before and after (the worker's own work) it is
    the reference. A reference the tests pass in as an argument arrives as the real one. Returns
    ``{guard: reference}``.
    """
    import importlib

    from volkit import VolkitError

    m = re.match(r"ex(\d\d)_", os.path.basename(path))
    number = m.group(1) if m else "??"
    guards = {}
    for dotted in names:
        module, _, attr = dotted.rpartition(".")
        try:
            original = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError):
            continue

        def guard(*args, _original=original, _dotted=dotted, **kwargs):
            if STUDENT["running"]:
                raise VolkitError(f"Exercise {number}: re-implement {_dotted}, don't call volkit's "
                                  f"{_dotted.rsplit('.', 1)[1]}")
            return _original(*args, **kwargs)

        guard.__name__, guard.__qualname__, guard.__doc__ = original.__name__, original.__qualname__, original.__doc__
        guards[guard] = original
        for mod in list(sys.modules.values()):
            if getattr(mod, "__name__", "").split(".")[0] == "volkit" and not mod.__name__.startswith("volkit.course"):
                for k, v in list(vars(mod).items()):
                    if v is original:
                        setattr(mod, k, guard)
    return guards


def other_layers() -> dict:
    """The layers beside Landlock, as this process finds them: its user id, the seccomp filter (installed here,
    before the student's file is imported), its own network namespace, its process cap."""
    import resource

    off = set(os.environ.get("VOLKIT_SANDBOX_DISABLE", "").split(","))
    seccomp = False
    if "seccomp" not in off:
        from volkit.course import _seccomp

        try:
            seccomp = _seccomp.install()
        except OSError:
            seccomp = False
    try:
        netns = str(os.stat("/proc/self/ns/net").st_ino) != os.environ.get("VOLKIT_SANDBOX_PARENT_NETNS", "")
    except OSError:
        netns = False
    nproc = resource.getrlimit(resource.RLIMIT_NPROC)[0]
    return {"uid": os.getuid(), "seccomp": seccomp, "netns": netns,
            "nproc": nproc if nproc != resource.RLIM_INFINITY and os.getuid() != 0 else None}


def main(argv):
    rfd, wfd, path = int(argv[0]), int(argv[1]), argv[2]
    import numpy as np

    from volkit.course import _codec
    from volkit.course.impl import ImplementationError, import_file
    from pathlib import Path

    def send(msg):
        _codec.send(wfd, msg)

    def recv():
        return _codec.recv(rfd, safe=False)

    volumes = {}
    generators = []  # (handle, Generator) passed in the current call

    def callback(handle):
        def call(*args, **kwargs):
            send(("callback", handle, enc(args), enc(kwargs)))
            kind, payload = recv()
            if kind == "cb_error":
                raise RuntimeError(payload)
            return dec(payload)

        call.__name__ = f"callback{handle}"
        return call

    module = None

    def dec(x):
        if isinstance(x, dict) and "k" in x:
            k = x["k"]
            if k == "tuple":
                return tuple(dec(v) for v in x["v"])
            if k == "list":
                return [dec(v) for v in x["v"]]
            if k == "dict":
                return {dec(a): dec(b) for a, b in x["v"]}
            if k == "volume":
                from volkit import Volume

                if x["data"] is not None:
                    volumes[x["id"]] = Volume(x["data"], x["spacing"], x["origin"], x["name"], direction=x.get("direction"))
                    while len(volumes) > 8:  # keep the memory bounded: forget the oldest volumes
                        volumes.pop(next(iter(volumes)))
                return volumes[x["id"]]
            if k == "generator":
                state = dec(x["state"])
                bg = getattr(np.random, state["bit_generator"])()
                bg.state = state
                gen = np.random.Generator(bg)
                generators.append((x["handle"], gen))
                return gen
            if k == "scene":
                from volkit import Camera, Scene

                return Scene(dec(x["volume"]), dec(x["transfer"]), Camera(**dec(x["camera"])), background=dec(x["background"]),
                             name=x["name"], options=dec(x["options"]), lights=tuple(dec(lt) for lt in x["lights"]),
                             phase=dec(x["phase"]), surfaces=tuple(dec(sf) for sf in x.get("surfaces", ())))
            if k == "light":
                from volkit import light

                if x["type"] not in ("PointLight", "DirectionalLight", "AmbientLight", "SpotLight", "ProjectiveLight"):
                    raise ValueError(f"unknown light {x['type']}")
                return getattr(light, x["type"])(**x["v"])
            if k in ("surface", "material"):
                from volkit import surface

                allowed = ("Plane", "Sphere", "Mesh") if k == "surface" else ("Lambert", "BlinnPhong")
                if x["type"] not in allowed:
                    raise ValueError(f"unknown {k} {x['type']}")
                return getattr(surface, x["type"])(**{f: dec(v) for f, v in x["v"].items()})
            if k == "henyey_greenstein":
                from volkit import light

                return light.henyey_greenstein(x["g"])
            if k == "tf_points":
                from volkit import TransferFunction

                return TransferFunction.from_points(x["values"], x["sigma_t"], x["emission"], name=x["name"],
                                                    albedo=x["albedo"])
            if k == "tf_callback":
                from volkit import TransferFunction

                albedo = None if x["albedo"] is None else callback(x["albedo"])
                return TransferFunction(callback(x["handle"]), domain=x["domain"], name=x["name"], albedo=albedo)
            if k == "ref":
                import importlib

                obj = importlib.import_module(x["module"])
                for part in x["name"].split("."):
                    obj = getattr(obj, part)
                return guards.get(obj, obj)  # a reference the tests hand over is the real one
            if k == "own":
                return getattr(module, x["name"])
            if k == "callback":
                return callback(x["handle"])
            if k == "field":
                volume, transfer, reconstruct, classify = (dec(x[n]) for n in ("volume", "transfer", "reconstruct", "classify"))

                def field(points):
                    return classify(volume, transfer, points, reconstruct)

                return field
            raise ValueError(f"unknown tag {k}")
        return x

    def enc(x, depth=0):
        from volkit.march import MarchResult

        if depth > 20:
            raise TypeError("a value nested too deeply")
        if isinstance(x, tuple):
            return {"k": "tuple", "v": [enc(v, depth + 1) for v in x]}
        if isinstance(x, list):
            return {"k": "list", "v": [enc(v, depth + 1) for v in x]}
        if isinstance(x, dict):
            return {"k": "dict", "v": [(enc(a, depth + 1), enc(b, depth + 1)) for a, b in x.items()]}
        from volkit import Volume

        if isinstance(x, Volume):
            return {"k": "volume_data", "data": np.asarray(x.data), "spacing": x.spacing, "origin": x.origin, "name": x.name,
                    "direction": np.asarray(x.direction) if x.oblique else None}
        if isinstance(x, MarchResult):
            return {"k": "marchresult", "v": {f: enc(getattr(x, f), depth + 1) for f in
                                              ("radiance", "transmittance", "samples", "terminated", "depth", "record",
                                               "evaluated", "value")}}
        if isinstance(x, np.ndarray) and x.dtype.hasobject:
            try:
                x = x.astype(np.float64)
            except (TypeError, ValueError):
                raise TypeError("a numpy array of Python objects (dtype=object)") from None
        _codec.check_plain(x)
        return x

    def describe(exc):
        import errno

        if isinstance(exc, OSError) and exc.errno == errno.EFBIG:
            return "OSError", "your code wrote more than the 64 MiB allowed (printed output or a file): File too large"
        if isinstance(exc, SystemExit):
            return "SystemExit", f"your code called sys.exit({exc.code!r}); return a value instead"
        return type(exc).__name__, str(exc)

    confinement = {"abi": 0, "fs": False, "net": False, "signals": False}
    layers = other_layers()
    if os.environ.get("VOLKIT_LANDLOCK", "1") != "0":
        from volkit.course import _landlock

        import volkit

        writable = [p for p in os.environ.get("VOLKIT_SANDBOX_WRITABLE", "").split(os.pathsep) if p]
        readable = [p for p in os.environ.get("VOLKIT_SANDBOX_READABLE", "").split(os.pathsep) if p]
        try:  # before the student's code runs: it cannot undo this
            confinement = _landlock.confine(writable, readable=[os.path.dirname(volkit.__file__), *readable])
        except OSError as exc:
            confinement["error"] = str(exc)
    confinement.update(layers)
    grader_uid = os.environ.get("VOLKIT_SANDBOX_GRADER_UID", "")
    own_uid = grader_uid.isdigit() and os.getuid() != int(grader_uid)  # a private user id is a barrier too
    if os.environ.get("VOLKIT_SANDBOX_REQUIRE") == "fs" and not (confinement["fs"] or own_uid):
        # Fail closed: the grader asked for confinement and it could not be set up; the student's file is not run.
        confinement["refused"] = True
        why = confinement.get("error") or ("turned off" if confinement["abi"] == 0 and os.environ.get("VOLKIT_LANDLOCK") == "0"
                                           else "no Landlock in this kernel")
        send(("refused", confinement, f"the grader refused to run this file: the sandbox could not confine it ({why})"))
        return 0
    guards = forbid_references([n for n in os.environ.get("VOLKIT_SANDBOX_REIMPLEMENT", "").split(",") if n],
                               str(Path(path)))
    try:
        STUDENT["running"] = True
        if path.endswith(".glsl"):
            module = glsl_module(Path(path))
        else:
            module = import_file(Path(path), Path(path).stem)
        STUDENT["running"] = False
    except ImplementationError as exc:
        send(("import_error", str(exc)))
        return 0
    except BaseException as exc:  # noqa: BLE001 - anything the student's import does
        name, msg = describe(exc)
        tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)[-3:])
        send(("import_error", f"{Path(path).name} raised {name} while being imported: {msg}\n{tb}"))
        return 0
    send(("ready", confinement))
    while True:
        try:
            msg = recv()
        except EOFError:
            return 0
        kind = msg[0]
        if kind == "attr":
            name = msg[1]
            if not hasattr(module, name):
                names = sorted(n for n, v in vars(module).items() if callable(v) and not n.startswith("_"))
                send(("attr_missing", names))
            else:
                value = getattr(module, name)
                if callable(value):
                    send(("attr_callable", None))
                else:
                    try:
                        send(("attr_value", enc(value)))
                    except TypeError as exc:
                        send(("attr_missing_value", str(exc)))
        elif kind == "call":
            _, name, args, kwargs = msg
            generators.clear()
            try:
                fn = getattr(module, name)
                call_args, call_kwargs = dec(args), dec(kwargs)
                STUDENT["running"] = True
                try:
                    result = fn(*call_args, **call_kwargs)
                finally:
                    STUDENT["running"] = False
            except BaseException as exc:  # noqa: BLE001
                ename, emsg = describe(exc)
                tb = traceback.extract_tb(exc.__traceback__)
                own = [f for f in tb if f.filename == str(Path(path))]
                where = f" (line {own[-1].lineno} of {Path(path).name}: {own[-1].line})" if own else ""
                send(("raise", ename, emsg[:4000], where, "".join(traceback.format_list(tb[-4:]))[-3000:]))
                continue
            try:
                payload = enc(result)
            except TypeError as exc:
                send(("raise", "TypeError", f"{name}() returned a value the grader cannot use ({exc}); "
                      "return numbers, tuples and numpy arrays of numbers", "", ""))
                continue
            states = []
            for handle, gen in generators:
                try:
                    states.append((handle, enc(gen.bit_generator.state)))
                except TypeError:
                    pass
            send(("return", payload, states))
        elif kind == "exit":
            return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
