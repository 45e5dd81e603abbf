"""
The numeric kernels, compiled or interpreted: the one switch between them (no rclpy).

A kernel is one Python module written in Cython's pure-Python mode (``quad_sim.rk4_kernel``,
``quad_estimator.smc_kernel``, ``quad_control.lqr_kernel``, ``quad_control.kalman_kernel``,
``quad_core.wire_kernel``, and ``quad_core.jets``, whose ``Jet`` the law's kernel uses as a C
type through ``jets.pxd``, and ``quad_core.blas``, numpy's own BLAS functions for the kernels
whose products must be numpy's to the bit): the single source of its equations. ``colcon
build`` compiles it into a C extension when Cython is installed (each package's
``setup.py``, built with ``-ffp-contract=off``); the same file runs interpreted
where it was not built, or when asked for. Both forms do the same IEEE double operations in
the same order, so they give the same numbers to the bit (each kernel's test checks it on
random inputs); compiled is some ten to forty times faster.

The backend: ``load(name, backend)`` with ``backend`` ``compiled`` (the built extension, or
the source where none was built) or ``python`` (always the source, interpreted); its default
is the environment variable :data:`ENV` (``QUAD_KERNELS=python`` for a whole process: every
node and the offline twin), else ``compiled``.
"""

import importlib
import importlib.util
import os
import sys

from quad_core.errors import ConfigError

#: the kernel backends (:func:`load`)
BACKENDS = ('compiled', 'python')
#: the environment variable that sets the default backend of a process
ENV = 'QUAD_KERNELS'


def default_backend():
    """
    Return the process's default backend: :data:`ENV` if set, else ``compiled``.

    :raises ConfigError: for a value that is not one of :data:`BACKENDS`.
    """
    b = os.environ.get(ENV, '') or 'compiled'
    if b not in BACKENDS:
        raise ConfigError('%s must be one of %s (got %r)' % (ENV, ', '.join(BACKENDS), b))
    return b


def load(name, backend=None):
    """
    Return the kernel module ``name`` in the backend asked for.

    :param name: module path, e.g. ``quad_estimator.smc_kernel``.
    :param backend: ``compiled`` or ``python`` (default: :func:`default_backend`).
    :returns: the module; its ``COMPILED`` says which form it is.
    :raises ConfigError: for an unknown backend.
    """
    backend = backend or default_backend()
    if backend not in BACKENDS:
        raise ConfigError('kernel backend must be one of %s (got %r)'
                          % (', '.join(BACKENDS), backend))
    mod = importlib.import_module(name)
    if backend == 'compiled' or not mod.COMPILED:
        return mod
    alias = name + '__interpreted'
    if alias not in sys.modules:
        path = os.path.join(os.path.dirname(mod.__file__), name.rsplit('.', 1)[1] + '.py')
        spec = importlib.util.spec_from_file_location(alias, path)
        src = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(src)
        sys.modules[alias] = src
    return sys.modules[alias]


def extensions(package, names, argv=None):
    """
    Return the C extensions of ``package``'s kernel modules, for its ``setup.py``.

    Cython translates each ``package/name.py`` into C beside colcon's build
    (``--build-base``, never in the source tree; a temporary folder for a bare
    ``build_ext``); an extension that fails to compile is skipped (``optional``: the module
    then runs interpreted). Nothing is built without Cython, or for colcon's ``--dry-run``.

    :param package: the package's name.
    :param names: its kernel modules' names.
    :param argv: the setup script's arguments (default ``sys.argv``).
    :returns: list of ``setuptools.Extension``.
    """
    import tempfile
    argv = sys.argv if argv is None else argv
    try:
        from Cython.Build import cythonize
        from setuptools import Extension
    except ImportError:
        return []
    if '--build-base' in argv[:-1]:
        base = argv[argv.index('--build-base') + 1]
    elif 'build_ext' in argv:
        base = tempfile.mkdtemp(prefix='quad_cython_')
    else:
        return []
    # (the .pxd of quad_core's own kernels, cimported by others: where this module is)
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return cythonize([Extension('%s.%s' % (package, n), ['%s/%s.py' % (package, n)],
                                optional=True, extra_compile_args=['-ffp-contract=off'])
                      for n in names], language_level=3, quiet=True,
                     build_dir=os.path.join(base, 'cython'), include_path=[here])
