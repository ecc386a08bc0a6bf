"""What the single environments on a native core share: argument checks (actions, render
mode and size), the derivation of the core's episode seed, and :class:`NativeEnv`, the
Gymnasium ``Env`` base of ``QuadTrot-v0`` (:mod:`.quadtrot`) and ``QuadCPG-v0``
(:mod:`.quadcpg`), which knows neither by name."""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import gymnasium as gym
import numpy as np


def indent(table: str) -> str:
    """``table`` with every line indented by four spaces (for a class docstring)."""
    return "\n".join("    " + line for line in table.splitlines())


def core_seed(rng: np.random.Generator) -> int:
    """The Rust core's episode seed drawn from a Gymnasium generator (the same derivation in
    the single env and the vector batch, so that they give the same bits)."""
    return int(rng.integers(0, 2**63 - 1))


def check_actions(actions: Any, shape: tuple[int, ...], name: str = "action") -> np.ndarray:
    """``actions`` as a float64 array of ``shape``: real numbers only (complex numbers,
    strings — numeric ones included —, booleans and objects raise ``ValueError``, as do NaN
    and inf)."""
    raw = np.asarray(actions)
    if raw.dtype.kind not in "fiu":
        raise ValueError(
            f"{name} = {actions!r} is invalid: expected real numbers (got dtype {raw.dtype})"
        )
    # The shape is checked before the conversion: np.ascontiguousarray makes a 0-d array 1-d.
    if raw.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {raw.shape}")
    a = np.ascontiguousarray(raw, dtype=np.float64)
    if not np.isfinite(a).all():
        raise ValueError(f"{name} = {a!r} is invalid: expected finite numbers (no NaN or inf)")
    return a


#: What pyo3 says when a native handle is used by two threads at once.
_BORROWED = ("Already borrowed", "Already mutably borrowed")


@contextmanager
def single_thread(what: str) -> Iterator[None]:
    """Turns pyo3's "Already borrowed" — the native handle in use by another thread — into a
    ``RuntimeError`` that says why: ``what`` (an env, a batch) is not thread-safe."""
    try:
        yield
    except RuntimeError as exc:
        if str(exc) not in _BORROWED:
            raise
        raise RuntimeError(
            f"{what} was used by two threads at once: an env is not thread-safe. Use one env "
            "per thread, or one native batch (gym.make_vec) stepping all of them in Rust"
        ) from exc


def check_render(render_mode: str | None, render_size: tuple[int, int]) -> tuple[int, int]:
    """Validates ``render_mode`` (None, "rgb_array" or "human") and ``render_size`` (width,
    height in px, integers in [16, 4096]); returns the size as ints."""
    if render_mode not in (None, "rgb_array", "human"):
        raise ValueError(
            f"render_mode = {render_mode!r} is invalid: expected None, 'rgb_array' or 'human'"
        )
    if isinstance(render_size, (str, bytes)) or not (
        isinstance(render_size, (tuple, list, np.ndarray)) and len(render_size) == 2
    ):
        raise ValueError(
            f"render_size = {render_size!r} is invalid: expected (width, height) in px, "
            "two integers in [16, 4096]"
        )
    w, h = render_size
    for i, x in enumerate((w, h)):
        if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or not 16 <= x <= 4096:
            raise ValueError(
                f"render_size[{i}] = {x!r} is invalid: expected an integer in [16, 4096]"
            )
    return int(w), int(h)


class NativeEnv(gym.Env):
    """What the envs on a native core handle (``self._core``) share: their construction
    (the subclass's ``_make_config`` and ``_make_core``, then its ``_build``), rendering
    through the core's headless software renderer (``"rgb_array"``, or a matplotlib window
    for ``"human"``), closing, ``copy.deepcopy`` (the core is copied mid-episode) and pickling
    (the episode in progress as its record)."""

    _title = "quadgait"
    _figure: Any = None

    #: The validated configuration of keywords (physical units, derived sizes and bounds).
    _make_config: Callable[..., dict[str, Any]]

    def __init__(
        self,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 480),
        **kwargs: Any,
    ) -> None:
        w, h = check_render(render_mode, render_size)
        self._kwargs = dict(kwargs)  # for pickling
        self._config = type(self)._make_config(**kwargs)
        self._core = self._make_core(kwargs)
        self.render_mode = render_mode
        self.render_size = (int(w), int(h))
        self._build()

    @staticmethod
    def _make_core(kwargs: dict[str, Any]) -> Any:
        """The native handle of the keywords ``kwargs``."""
        raise NotImplementedError

    def _build(self) -> None:
        """The spaces and the step interval of ``self._config``."""
        raise NotImplementedError

    def _set_interval(self, dt: float) -> None:
        """Sets ``self.dt`` (s, one env step) and ``render_fps = 1/dt`` (one frame per step,
        so a recorded video plays in real time); no figure yet, the core not yet seeded."""
        self.dt = dt
        fps = 1.0 / dt
        self.metadata = {
            **type(self).metadata,
            "render_fps": round(fps) if abs(fps - round(fps)) < 1e-9 * fps else fps,
        }
        self._figure = None
        self._seeded = False

    @property
    def reset_options(self) -> dict[str, tuple[float, float, str]]:
        """The keys ``reset(options=...)`` takes in this configuration, ``{name: (low, high,
        unit)}`` (bounds inclusive)."""
        return {
            name: (low, high, unit)
            for name, low, high, unit, refused in self._core.reset_options()
            if refused is None
        }

    @property
    def config(self) -> dict[str, Any]:
        """The validated configuration (physical units), with the derived sizes and bounds."""
        return dict(self._config)

    def _reset_core(self, seed: int | None, options: dict | None = None) -> np.ndarray:
        """Gymnasium's reset of the generator, then the core's: the Rust core owns the
        episode's randomness and is seeded from Gymnasium's generator (itself seeded by
        ``seed``, or from OS entropy the first time; the derivation of the vector batches
        too). The core takes ``options`` (``self.reset_options`` lists them) for the episode
        and refuses unknown keys and values out of range with ``ValueError`` before anything
        changes. Returns the first observation (and renders it in ``"human"`` mode)."""
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options = {options!r} is invalid: expected None or a dict")
        # Checked before Gymnasium's generator moves: a refused reset changes nothing.
        self._core.check_reset_options(options)
        super().reset(seed=seed)
        with single_thread(self._title):
            if seed is not None or not self._seeded:
                obs = self._core.reset(core_seed(self.np_random), options)
                self._seeded = True
            else:
                obs = self._core.reset(None, options)
        if self.render_mode == "human":
            self.render()
        return obs

    def step(self, action):
        a = check_actions(action, self.action_space.shape)
        with single_thread(self._title):
            obs, reward, terminated, truncated, info = self._core.step(a)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        with single_thread(self._title):
            frame = self._core.render(*self.render_size)
        if self.render_mode == "rgb_array":
            return frame
        import matplotlib.pyplot as plt

        if self._figure is None:
            plt.ion()
            self._figure = plt.figure(self._title)
            self._image = self._figure.gca().imshow(frame)
            self._figure.gca().set_axis_off()
        else:
            self._image.set_data(frame)
        self._figure.canvas.draw_idle()
        plt.pause(1e-3)
        return None

    def close(self):
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None

    def __deepcopy__(self, memo):
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        for key, value in self.__dict__.items():
            if key == "_core":
                new._core = self._core.copy()
            elif key in ("_figure", "_image"):
                setattr(new, key, None)
            else:
                setattr(new, key, copy.deepcopy(value, memo))
        return new

    def __getstate__(self):
        # The episode in progress is pickled as its record (the generator at its reset and
        # the actions since), which the core replays bit for bit on loading.
        return {
            "kwargs": self._kwargs,
            "render_mode": self.render_mode,
            "render_size": self.render_size,
            "np_random": self._np_random,
            "seeded": self._seeded,
            "record": self._core.episode_record(),
            "options": dict(self._core.episode_options()),
        }

    def __setstate__(self, state):
        self.__init__(
            render_mode=state["render_mode"], render_size=state["render_size"], **state["kwargs"]
        )
        self._np_random = state.get("np_random")
        self._seeded = state.get("seeded", False)
        if "record" in state:
            self._core.replay(*state["record"], options=state.get("options"))
