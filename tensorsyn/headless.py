"""Choose MuJoCo's offscreen OpenGL backend before MuJoCo is imported, and quiet the GL/absl noise.

MuJoCo (``mujoco.GLContext``) and dm_control read ``MUJOCO_GL`` once, at import. With no ``DISPLAY``
and no ``MUJOCO_GL`` set, the default backend is GLFW, which needs an X server: a headless machine
trains, then dies at the first render. So ``import tensorsyn`` (and ``import tasks``) sets
``MUJOCO_GL=egl`` when an EGL device initialises (a GPU, or Mesa's software EGL), else ``osmesa``.
A ``MUJOCO_GL`` the user set, or a ``DISPLAY``, is left alone. :data:`CHOICE` says what was decided
and by whom (the user, the Makefile -- which marks its default with ``TENSORSYN_GL_SOURCE=Makefile`` --
or this module); :func:`tensorsyn.runs.start_run` logs it and records it in ``run.json``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os

_EGL_PLATFORM_DEVICE_EXT = 0x313F
GL_SOURCE = "TENSORSYN_GL_SOURCE"  # who set MUJOCO_GL when it was not the user (the Makefile exports it)


def _egl_works() -> bool:
    """Whether an EGL device display initialises (what ``mujoco.egl`` needs), probed with ctypes so
    that neither MuJoCo nor PyOpenGL is imported yet."""
    name = ctypes.util.find_library("EGL") or "libEGL.so.1"
    try:
        egl = ctypes.CDLL(name)
    except OSError:
        return False
    get_proc = egl.eglGetProcAddress
    get_proc.restype, get_proc.argtypes = ctypes.c_void_p, [ctypes.c_char_p]
    query_ptr, display_ptr = get_proc(b"eglQueryDevicesEXT"), get_proc(b"eglGetPlatformDisplayEXT")
    if not query_ptr or not display_ptr:
        return False
    query = ctypes.CFUNCTYPE(ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p),
                             ctypes.POINTER(ctypes.c_int))(query_ptr)
    get_display = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p)(display_ptr)
    egl.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    egl.eglTerminate.argtypes = [ctypes.c_void_p]
    devices, count = (ctypes.c_void_p * 8)(), ctypes.c_int(0)
    if not query(8, devices, ctypes.byref(count)):
        return False
    for device in devices[: count.value]:
        display = get_display(_EGL_PLATFORM_DEVICE_EXT, device, None)
        if display and egl.eglInitialize(display, None, None):
            egl.eglTerminate(display)
            return True
    return False


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) if unset on a machine without a display; return
    a sentence saying which backend is used and why."""
    if os.environ.get("MUJOCO_GL"):
        return f"MUJOCO_GL={os.environ['MUJOCO_GL']} (set by the {os.environ.get(GL_SOURCE) or 'user'})"
    if os.environ.get("DISPLAY"):
        return f"MuJoCo's default GL backend (DISPLAY={os.environ['DISPLAY']})"
    backend = "egl" if _egl_works() else "osmesa"
    os.environ["MUJOCO_GL"] = backend
    os.environ.setdefault("PYOPENGL_PLATFORM", backend)
    why = "an EGL device initialised" if backend == "egl" else "no EGL device initialised"
    return f"MUJOCO_GL={backend} (no DISPLAY; {why})"


def quiet_noise() -> None:
    """absl's INFO lines (dm_control's backend choice) and PyOpenGL's accelerate notice to WARNING."""
    for name in ("absl", "OpenGL", "OpenGL.acceleratesupport"):
        logging.getLogger(name).setLevel(logging.WARNING)


CHOICE = choose_backend()
quiet_noise()
