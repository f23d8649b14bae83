"""The course workflow: exercises generated from solutions, the autograder, the student pack, lessons.

* :mod:`volkit.course.impl` -- load the implementation under test (``--impl solutions|exercises|PATH``)
* :mod:`volkit.course.generate` -- ``solutions/`` -> ``exercises/`` (regions become stubs)
* :mod:`volkit.course.sandbox` -- run a student's functions in a separate, resource-limited process
* :mod:`volkit.course.feedback` -- where a student is wrong: first diverging sample, difference images, statistics
* :mod:`volkit.course.grade` -- ``volkit grade``: points, terminal summary, HTML report, Gradescope ``results.json``
* :mod:`volkit.course.release` -- ``volkit release``: the student pack
* :mod:`volkit.course.lessons` -- ``volkit lesson N|all`` and the ray-marching animation
* :mod:`volkit.course.site` -- ``volkit site``: the course web site (every lesson executed, with its figures)
"""
