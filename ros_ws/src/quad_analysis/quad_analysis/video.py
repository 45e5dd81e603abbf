"""
A video of a formation flight, rendered offscreen with MuJoCo (no ROS).

:func:`render_video` draws a run's arrays (:func:`quad_analysis.formation_report.read_bag`, or
an offline run) into ``flight.mp4``: every vehicle as a body in its agent's colour at its
position and yaw, the leader as a white sphere, the digraph flown at that instant as lines from
each agent to the nodes it receives, the ground (the report's ``ground_z_m``), a camera that
follows the leader, the sim time on the frame. MuJoCo's renderer runs on EGL or, failing that,
OSMesa; frames are encoded by ffmpeg (``imageio-ffmpeg``). When no offscreen GL is there,
:class:`VideoUnavailable` says what to install (Debian ``libosmesa6``) and the caller goes on
without a video.
"""

import os

import numpy as np

from .plotting import agent_colors

#: frames per sim second and the frame's size (pixels)
FPS, WIDTH, HEIGHT = 10, 480, 360
#: the camera: distance from the leader (m), elevation (deg), azimuth turn per sim s (deg)
CAMERA_DISTANCE_M, CAMERA_ELEVATION_DEG, CAMERA_TURN_DEG_PER_S = 9.0, -25.0, 3.0


class VideoUnavailable(RuntimeError):
    """No offscreen rendering here (the message names what to install)."""


def _gl():
    """
    Return MuJoCo with an offscreen GL backend for its renderer (EGL, else OSMesa).

    MuJoCo picks its GL backend from ``MUJOCO_GL`` when it is first imported, which may have
    been for the physics (``physics: mujoco``) with none set: the backend's context class is
    then set here, the one the renderer makes its context with. PyOpenGL's platform is fixed
    at its first import as well (``PYOPENGL_PLATFORM``), so a backend that failed may leave
    the next without one: EGL comes with Debian's libosmesa6 (the issue's check).
    """
    import importlib
    import sys
    errors = []
    wanted = os.environ.get('MUJOCO_GL', '').lower()
    for backend in [wanted] if wanted in ('egl', 'osmesa') else ['egl', 'osmesa']:
        os.environ['MUJOCO_GL'] = backend
        if 'OpenGL' not in sys.modules:
            os.environ['PYOPENGL_PLATFORM'] = backend
        try:
            import mujoco
            from mujoco.rendering.classic import gl_context
            gl_context.GLContext = importlib.import_module('mujoco.' + backend).GLContext
            mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 8, 8).close()
            return mujoco
        except Exception as exc:        # (an absent library shows as any of several errors)
            errors.append('%s: %s' % (backend, str(exc).splitlines()[0] if str(exc) else
                                      type(exc).__name__))
    raise VideoUnavailable('no offscreen OpenGL for the video (%s): install Debian\'s '
                           'libosmesa6 (apt-get install libosmesa6; it brings EGL too)'
                           % '; '.join(errors))


def scene_xml(n, arm_m, ground_z_m, colors):
    """
    Return the MJCF of the scene: the ground, one mocap body per vehicle, the leader.

    :param n: agents.
    :param arm_m: the vehicle's arm (m; its drawn size).
    :param ground_z_m: the ground's z (m).
    :param colors: one RGB(A) per agent.
    :returns: str (XML).
    """
    a = float(arm_m)
    bodies = []
    for i in range(n):
        c = ' '.join('%.3f' % x for x in list(colors[i])[:3]) + ' 1'
        rotors = ''.join(
            '<geom type="cylinder" size="%r %r" pos="%r %r 0" rgba="%s"/>'
            % (0.45 * a, 0.02 * a, float(a * np.cos(k)), float(a * np.sin(k)), c)
            for k in np.pi / 4 + np.arange(4) * np.pi / 2)
        bodies.append('<body name="v%d" mocap="true"><geom type="box" size="%r %r %r" '
                      'rgba="%s"/><geom type="capsule" fromto="%r 0 0 %r 0 0" size="%r" '
                      'rgba="%s"/><geom type="capsule" fromto="0 %r 0 0 %r 0" size="%r" '
                      'rgba="%s"/>%s</body>' % (
                          i + 1, 0.3 * a, 0.3 * a, 0.12 * a, c, -a, a, 0.06 * a, c, -a, a,
                          0.06 * a, c, rotors))
    return ('<mujoco><visual><global offwidth="%d" offheight="%d"/></visual>'
            '<asset><texture name="grid" type="2d" builtin="checker" width="512" '
            'height="512" rgb1=".25 .28 .3" rgb2=".32 .35 .38"/><material name="grid" '
            'texture="grid" texrepeat="40 40"/></asset><worldbody>'
            '<light pos="0 0 30" dir="0 0 -1" directional="true" castshadow="false"/>'
            '<geom type="plane" size="200 200 1" pos="0 0 %r" material="grid"/>'
            '<body name="leader" mocap="true"><geom type="sphere" size="%r" '
            'rgba="1 1 1 1"/></body>%s</worldbody></mujoco>'
            % (WIDTH, HEIGHT, float(ground_z_m), 0.4 * a, ''.join(bodies)))


def _stamp(img, text):
    """Write ``text`` in the frame's top left corner (Pillow's default font)."""
    from PIL import Image, ImageDraw
    im = Image.fromarray(img)
    ImageDraw.Draw(im).text((8, 6), text, fill=(255, 255, 255))
    return np.asarray(im)


def frames(log, graphs, ground_z_m, arm_m=0.2, fps=FPS, mujoco=None):
    """
    Yield the video's pictures of a run, one RGB uint8 array each.

    :param log: arrays with ``t``, ``p`` (T, n, 3), ``psi`` (T, n), ``p0`` (T, 3) and
        ``graph`` (T: the index of the digraph flown).
    :param graphs: the formation's digraphs (n x (n + 1) each, column 0 the leader).
    :param ground_z_m: the ground's z (m).
    :param arm_m: the drawn vehicles' arm (m).
    :param fps: frames per sim second.
    :param mujoco: the module on an offscreen backend (default: :func:`_gl`'s).
    :returns: generator.
    """
    mj = mujoco or _gl()
    t, p, psi, p0 = (np.asarray(log[k], dtype=float) for k in ('t', 'p', 'psi', 'p0'))
    n = p.shape[1]
    model = mj.MjModel.from_xml_string(scene_xml(n, arm_m, ground_z_m, agent_colors(n)))
    data = mj.MjData(model)
    renderer = mj.Renderer(model, HEIGHT, WIDTH)
    cam = mj.MjvCamera()
    cam.type = mj.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.elevation = CAMERA_DISTANCE_M, CAMERA_ELEVATION_DEG
    times = np.arange(0.0, t[-1] + 1e-9, 1.0 / fps)
    try:
        for ts in times:
            k = min(int(np.searchsorted(t, ts - 1e-9)), len(t) - 1)
            where = [p0[k]] + [p[k, i] for i in range(n)]
            if not np.all(np.isfinite(p0[k])):
                where[0] = np.zeros(3)
            data.mocap_pos[0] = where[0]
            for i in range(n):
                ok = np.all(np.isfinite(p[k, i])) and np.isfinite(psi[k, i])
                data.mocap_pos[i + 1] = p[k, i] if ok else [0.0, 0.0, ground_z_m - 10.0]
                yaw = psi[k, i] if ok else 0.0
                data.mocap_quat[i + 1] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
            mj.mj_forward(model, data)
            cam.lookat[:] = where[0]
            cam.azimuth = 90.0 + CAMERA_TURN_DEG_PER_S * ts
            renderer.update_scene(data, cam)
            g = np.asarray(graphs[int(log['graph'][k])]) if 'graph' in log else None
            if g is not None:
                _edges(mj, renderer.scene, g, where, arm_m)
            yield _stamp(renderer.render(), 't = %.2f s   digraph %d' % (
                ts, int(log['graph'][k]) + 1 if 'graph' in log else 1))
    finally:
        renderer.close()


def _edges(mj, scene, g, where, arm_m):
    """Draw each edge of digraph ``g`` as a line into the scene (receiver i from node j)."""
    for i in range(g.shape[0]):
        for j in range(g.shape[1]):
            if g[i, j] <= 0 or j == i + 1 or scene.ngeom >= scene.maxgeom:
                continue
            a, b = np.asarray(where[j], dtype=float), np.asarray(where[i + 1], dtype=float)
            if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
                continue
            geom = scene.geoms[scene.ngeom]
            mj.mjv_initGeom(geom, mj.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3),
                            np.zeros(9), np.array([1.0, 0.85, 0.2, 0.9], dtype=np.float32))
            mj.mjv_connector(geom, mj.mjtGeom.mjGEOM_LINE, 2.0, a, b)
            scene.ngeom += 1


def render_video(log, graphs, ground_z_m, path, arm_m=0.2, fps=FPS):
    """
    Render a run to an MP4 file (H.264 through ffmpeg).

    :param log: see :func:`frames`.
    :param graphs: the formation's digraphs.
    :param ground_z_m: the ground's z (m).
    :param path: the MP4 file.
    :param arm_m: the drawn vehicles' arm (m).
    :param fps: frames per sim second (the video plays in sim time).
    :returns: the number of frames written.
    :raises VideoUnavailable: without offscreen GL.
    """
    import imageio_ffmpeg
    mj = _gl()
    writer = imageio_ffmpeg.write_frames(path, (WIDTH, HEIGHT), fps=fps, quality=7,
                                         macro_block_size=8)
    writer.send(None)
    count = 0
    try:
        for frame in frames(log, graphs, ground_z_m, arm_m, fps, mj):
            writer.send(np.ascontiguousarray(frame))
            count += 1
    finally:
        writer.close()
    return count
