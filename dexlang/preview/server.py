"""The preview server: a Viser server showing one plan, with its timeline, panels and recorder.

:func:`start_preview` takes the plan's records (:class:`dexlang.plan.Plan`), the compiled program
and the hand's kinematic model, starts ``viser.ViserServer`` on ``host`` (loopback by default) and
returns a :class:`PreviewServer`.  The timeline (play/pause, step slider, speed, jump to a move)
and the option checkboxes live in the GUI panel, with a few lines saying what the arrows and
colours mean; the move dropdown follows the step shown (the scrubber, playing), and choosing a
move jumps to its first step; a background thread advances the step while playing.
:meth:`PreviewServer.update` swaps in a new plan (the REPL keeps the preview in step with its
session that way) and :meth:`PreviewServer.record` writes a ``.viser`` recording.

A program whose grasp the planner chose (contact ranges, ``grasp best of``) is previewed with
its top grasps (:class:`GraspOption`, best first): a *Grasp* dropdown at the top of the panel
switches between their plans at the same step, so that a person compares them as the report's
Fig. 9 compares grasp configurations.

:attr:`PreviewServer.url` is the address listened on (``http://[::1]:8080/`` for IPv6);
:meth:`PreviewServer.notices` says when the asked port was busy and another was taken (Viser
moves to the next free one), and warns when the server listens beyond this machine.
"""

from __future__ import annotations

import contextlib
import io
import ipaddress
import socket
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import viser
from msgspec import Struct

from dexlang.compiled.ir import Program
from dexlang.errors import DexError, UsageError
from dexlang.plan import Plan
from dexlang.preview.plan_view import PlanView
from dexlang.preview.plots import PlanPlots
from dexlang.preview.scene import ConeMode, PreviewScene
from dexlang.preview.skeleton import HandSkeleton
from dexlang.runtime.fig8 import Fig8

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "GraspOption",
    "PreviewServer",
    "start_preview",
    "check_listen",
    "is_loopback",
]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
_FRAME_PERIOD = 1.0 / 30.0
_PANEL_PERIOD = 0.25  # s between plot-cursor and Fig. 8 refreshes while playing
#: What the scene's arrows and colours mean (the Display folder).
LEGEND = (
    "**Arrows** leave each contact outward: the force the object exerts on the fingertip (the "
    "finger pushes the object with the opposite force f). Blue: the manipulation part -f_p, "
    "orange: the grasp (internal) part -f_h, black: the total -f. Inside the cone the contact "
    "holds; the cone turns from green to red as the friction or grasp margin shrinks. "
    "Magenta / purple: the external force / moment on the object at its origin."
)
HOLE_LEGEND = (
    "**Hole error**: the solid block is where the hole really is (red axis), the blue outline "
    "where the program believes it is (blue axis)."
)


class GraspOption(Struct, frozen=True):
    """One of the top grasps: its dropdown ``label`` (unique), a ``summary`` for a person, its
    plan (:class:`dexlang.plan.Plan`) and the program resolved to it."""

    label: str
    summary: str
    plan: Plan
    program: Program | None


def _set_value(handle: Any, value: object) -> None:
    """Set a GUI input's value, as a person would (its ``on_update`` callbacks run).  Through
    ``Any``: viser's typing declares ``value`` read-only on the props the handles inherit, while
    the handle's own setter is what runs."""
    handle.value = value


class _Timeline:
    """The timeline controls in the GUI panel.  ``on_step`` is called with the chosen step."""

    def __init__(self, server: viser.ViserServer, view: PlanView, preview: PreviewServer) -> None:
        self.view = view
        gui = server.gui
        last = view.step_count - 1
        with gui.add_folder("Timeline"):
            self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.slider = gui.add_slider(
                "step", min=0, max=max(last, 1), step=1, initial_value=0, disabled=last == 0
            )
            self.speed = gui.add_slider("speed", min=0.1, max=5.0, step=0.1, initial_value=1.0)
            self.labels = tuple(view.move_label(k) for k in range(len(view.moves))) or ("(no moves)",)
            self.jump = gui.add_dropdown("jump to move", self.labels, initial_value=self.labels[0])
            self.status = gui.add_markdown(view.status_text(0))
        with gui.add_folder("Display"):
            self.frames = gui.add_checkbox("frames", initial_value=False)
            self.cones = gui.add_dropdown(
                "friction cones", ("true", "linearised", "both", "none"), initial_value="true"
            )
            self.forces = gui.add_checkbox("forces", initial_value=True)
            self.legend = gui.add_markdown(self._legend())
        self._following = False
        self.play.on_click(lambda _: preview.toggle_play())
        self.slider.on_update(lambda _: preview._on_slider(int(self.slider.value)))
        self.jump.on_update(lambda _: self._on_jump(preview))
        self.frames.on_update(lambda _: preview.scene.set_frames_visible(bool(self.frames.value)))
        self.cones.on_update(lambda _: preview.scene.set_cone_mode(self._cone_mode()))
        self.forces.on_update(lambda _: preview.scene.set_forces_visible(bool(self.forces.value)))

    def _legend(self) -> str:
        """The Display folder's key to the scene (the hole part only for a hole with an error)."""
        holes = any(part.get("declared_pose") is not None for part in self.view.environment)
        return LEGEND + ("  \n" + HOLE_LEGEND if holes else "")

    def _on_jump(self, preview: PreviewServer) -> None:
        """A move chosen in the dropdown: jump to its start (not when the dropdown follows)."""
        if not self._following:
            preview._jump(self.labels.index(self.jump.value))

    def follow(self, step: int) -> None:
        """Show the move of ``step`` in the dropdown, without jumping to the move's start."""
        index = int(self.view.move_of_step[step])
        if 0 <= index < len(self.view.moves) and self.jump.value != self.labels[index]:
            self._following = True  # viser calls on_update synchronously: this is not a choice
            try:
                _set_value(self.jump, self.labels[index])
            finally:
                self._following = False

    def _cone_mode(self) -> ConeMode:
        """The chosen friction-cone display."""
        value = str(self.cones.value)
        return value if value in ("true", "linearised", "both", "none") else "true"  # type: ignore[return-value]

    def show_playing(self, playing: bool) -> None:
        """Relabel the play button."""
        self.play.label = "Pause" if playing else "Play"
        self.play.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY


class PreviewServer:
    """A running preview.  ``port``/``host``/``url`` say where; ``set_step`` moves the scene."""

    def __init__(
        self,
        server: viser.ViserServer,
        plan: Plan,
        program: Program | None,
        hand_model: Any,
        requested_port: int | None = None,
        grasps: Sequence[GraspOption] = (),
    ) -> None:
        self.server = server
        self.host = server.get_host()
        self.port = int(server.get_port())
        self.requested_port = requested_port
        self._lock = threading.RLock()
        self._playing = threading.Event()
        self._stopping = threading.Event()
        self._panel_time = 0.0
        self.grasps = tuple(grasps)
        self.grasp = 0  # the grasp shown, an index into ``grasps``
        self.hand_model = hand_model
        self._load(plan, program, hand_model)
        self._thread = threading.Thread(target=self._play_loop, name="dexlang-preview-play", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ set-up
    def _load(self, plan: Plan, program: Program | None, hand_model: Any) -> None:
        """Build scene, timeline and panels for ``plan`` (the grasp dropdown first, if any)."""
        if self.grasps:
            labels = tuple(g.label for g in self.grasps)
            with self.server.gui.add_folder("Grasp"):
                self.grasp_menu = self.server.gui.add_dropdown(
                    "grasp", labels, initial_value=labels[self.grasp]
                )
                self.grasp_text = self.server.gui.add_markdown(self.grasps[self.grasp].summary)
            self.grasp_menu.on_update(lambda _: self.choose_grasp(labels.index(str(self.grasp_menu.value))))
        view = PlanView.from_plan(plan)
        skeleton = HandSkeleton(hand_model)
        if tuple(view.finger_names) != skeleton.finger_names:
            raise DexError(
                f"the plan's fingers {list(view.finger_names)} do not match the hand model's "
                f"{list(skeleton.finger_names)}"
            )
        urdf = None
        if program is not None and program.hand.urdf:
            urdf = str(Path(program.file).parent / program.hand.urdf)  # absolute paths stay as they are
        self.view = view
        self.program = program
        self.scene = PreviewScene(self.server, view, skeleton, urdf)
        self.timeline = _Timeline(self.server, view, self)
        with self.server.gui.add_folder("Fig. 8: friction cones"):
            # drawn at twice the panel's width (~350 px): 14 pt text shows at ~13 px
            self.fig8 = Fig8(plan, columns=2, cell=2.6, font=14, dpi=140)
            self.fig8_image = self.server.gui.add_image(
                self.fig8.image(0), label="tangential force in each cone", format="png"
            )
        self.plots = PlanPlots(self.server, view)
        self.step = 0

    @property
    def url(self) -> str:
        """The address the server listens on, as a URL (an IPv6 address in brackets)."""
        return f"http://{_url_host(self.host)}:{self.port}/"

    def notices(self) -> list[str]:
        """Warnings for the user: a port taken because the asked one was busy, and listening
        beyond this machine (``--host 0.0.0.0``, ``::`` or a network address)."""
        out = []
        if self.requested_port and self.requested_port != self.port:
            out.append(f"note: port {self.requested_port} is in use; the preview took port {self.port}")
        if is_loopback(self.host):
            return out
        reach = f"anyone who can reach this machine on port {self.port} can see the plan"
        if self.host in ("", "0.0.0.0", "::"):
            local = f"http://{'[::1]' if ':' in self.host else '127.0.0.1'}:{self.port}/"
            out.append(
                f"warning: the preview listens on every network interface ({self.host or 'all'}): "
                f"{reach}; on this machine open {local}"
            )
        else:
            out.append(f"warning: the preview listens on {self.host}, a network address: {reach}")
        return out

    @property
    def step_count(self) -> int:
        """Steps in the current plan."""
        return self.view.step_count

    @property
    def playing(self) -> bool:
        """Whether the timeline is playing."""
        return self._playing.is_set()

    # ------------------------------------------------------------------ timeline
    def set_step(self, step: int) -> None:
        """Show plan step ``step`` (clamped) with its panels, and move the slider there."""
        step = int(np.clip(step, 0, self.step_count - 1))
        with self._lock:
            self._show(step, panels=True)
            _set_value(self.timeline.slider, step)

    def _show(self, step: int, panels: bool = True) -> None:
        """Move scene and status to ``step``; refresh the plots and Fig. 8 when ``panels``."""
        with self._lock:
            self.step = step
            self.scene.show_step(step)
            self.timeline.status.content = self.view.status_text(step)
            self.timeline.follow(step)
            if panels or time.monotonic() - self._panel_time > _PANEL_PERIOD:
                self._panel_time = time.monotonic()
                self.plots.set_step(step)
                self.fig8_image.image = self.fig8.image(step)

    def _on_slider(self, step: int) -> None:
        """A slider move: show the step unless it is the one already shown."""
        if step != self.step:
            self._show(step, panels=True)

    def _jump(self, move: int) -> None:
        """Go to the first step of move ``move``."""
        if 0 <= move < len(self.view.moves):
            self.set_step(self.view.moves[move].first_step)

    def play(self) -> None:
        """Start playing from the current step (from the start when at the end)."""
        if self.step >= self.step_count - 1:
            self.set_step(0)
        self._playing.set()
        self.timeline.show_playing(True)

    def pause(self) -> None:
        """Stop playing at the current step."""
        self._playing.clear()
        self.timeline.show_playing(False)
        self.set_step(self.step)

    def toggle_play(self) -> None:
        """Play when paused, pause when playing."""
        if self.playing:
            self.pause()
        else:
            self.play()

    def _play_loop(self) -> None:
        """Advance the step in plan time times the speed while playing."""
        plan_time, last = 0.0, time.monotonic()
        while not self._stopping.is_set():
            now = time.monotonic()
            if self._playing.is_set():
                with self._lock:
                    plan_time = max(plan_time, float(self.view.times[self.step]))
                    plan_time += (now - last) * float(self.timeline.speed.value)
                    step = self.view.step_at_time(plan_time)
                    if step != self.step:
                        self._show(step, panels=False)
                        _set_value(self.timeline.slider, step)
                    if step >= self.step_count - 1:
                        self._playing.clear()
                        self.timeline.show_playing(False)
                        self._show(step, panels=True)
            else:
                plan_time = float(self.view.times[self.step]) if self.step < self.step_count else 0.0
            last = now
            time.sleep(_FRAME_PERIOD)

    # ------------------------------------------------------------------ plans
    def choose_grasp(self, index: int) -> None:
        """Show the plan of grasp ``index`` (of :attr:`grasps`) at the step shown now (clamped)."""
        if not 0 <= index < len(self.grasps) or index == self.grasp:
            return
        with self._lock:
            step = self.step
            self._playing.clear()
            self.grasp = index
            option = self.grasps[index]
            self.server.gui.reset()
            self.server.scene.reset()
            self._load(option.plan, option.program, self.hand_model)
            self.set_step(step)

    def update(self, plan: Plan, program: Program | None, hand_model: Any) -> None:
        """Replace the shown plan (scene and GUI are rebuilt) and go to its last step; a new
        plan replaces the grasps to choose from, too."""
        with self._lock:
            self._playing.clear()
            self.grasps, self.grasp, self.hand_model = (), 0, hand_model
            self.server.gui.reset()
            self.server.scene.reset()
            self._load(plan, program, hand_model)
            self.set_step(self.step_count - 1)

    def node_names(self) -> list[str]:
        """Names of the scene nodes this preview created."""
        return self.scene.node_names()

    def node_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """``(wxyz, position)`` of scene node ``name`` as the server last sent them."""
        node = self.scene.node(name)
        return np.array(node.wxyz, dtype=float), np.array(node.position, dtype=float)

    def record(self, path: str | Path, speed: float = 1.0) -> Path:
        """Write the whole plan as a ``.viser`` recording that Viser's client replays offline.

        The scene is stepped through every plan step, sleeping the plan's time between steps
        (divided by ``speed``); the preview is left at the last step.
        """
        out = Path(path)
        with self._lock:
            self._playing.clear()
            self.scene.show_step(0)
            serializer = self.server.get_scene_serializer()
            times = self.view.times
            for step in range(1, self.step_count):
                serializer.insert_sleep(max(float(times[step] - times[step - 1]), 0.0) / speed)
                self.scene.show_step(step)
            self.step = self.step_count - 1
            data = serializer.serialize()
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(data)
        return out

    def stop(self) -> None:
        """Stop playing and shut the server down."""
        self._stopping.set()
        self._playing.clear()
        self._thread.join(timeout=2.0)
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()


def _url_host(host: str) -> str:
    """``host`` as it is written in a URL: an IPv6 address in brackets."""
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def is_loopback(host: str) -> bool:
    """Whether every address ``host`` names is a loopback address (only this machine reaches
    it); an unknown or empty host is not."""
    try:
        infos = socket.getaddrinfo(host or None, None, proto=socket.IPPROTO_TCP)
    except OSError:
        return False
    return bool(infos) and all(
        ipaddress.ip_address(str(info[4][0]).split("%")[0]).is_loopback for info in infos
    )


def check_listen(host: str, port: int) -> None:
    """Refuse a port outside 0-65535 or an interface this machine does not have, before Viser
    (whose server thread would otherwise fail and leave the caller waiting)."""
    if not 0 <= int(port) <= 65535:
        raise UsageError(f"port {port} is not a TCP port (0-65535)")
    try:
        family = socket.getaddrinfo(host, None)[0][0]
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            probe.bind((host, 0))
    except OSError as exc:
        raise UsageError(f"cannot listen on host '{host}': {exc.strerror or exc}") from None


def start_preview(
    plan: Plan,
    program: Program | None,
    hand_model: Any,
    *,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    grasps: Sequence[GraspOption] = (),
) -> PreviewServer:
    """Start a Viser server on ``host:port`` (the next free port if taken) showing ``plan``.

    ``plan`` is the plan's records (``dexlang.runtime.plan_program`` or ``dexlang.plan.read_plan``),
    ``program`` the compiled program (for the URDF of a URDF hand; may be None), ``hand_model`` its
    :class:`dexlang.kinematics.HandModel`.
    ``grasps``: the top grasps to switch between (the first is ``plan``'s), none for a program
    whose grasp was not chosen.
    """
    check_listen(host, port)
    with contextlib.redirect_stdout(io.StringIO()):  # viser prints a banner; callers print the URL
        server = viser.ViserServer(host=host, port=port, verbose=False)
    try:
        server.gui.configure_theme(control_width="large", show_logo=False, show_share_button=False)
        return PreviewServer(server, plan, program, hand_model, requested_port=port, grasps=grasps)
    except BaseException:
        server.stop()
        raise
