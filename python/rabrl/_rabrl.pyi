"""Type stubs of rabrl's extension module (docs/python.md)."""
from typing import Callable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

Weights = Union[Mapping[str, float], Sequence[float]]
Point = Tuple[float, float]

class FeatureMap:
    """A semantic terrain grid: per cell its features, or an obstacle."""
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def resolution(self) -> float:
        """metres per cell"""
    @property
    def origin(self) -> Tuple[float, float, float]:
        """(x, y, yaw) of the lower-left corner, metres and radians"""
    @property
    def feature_names(self) -> list[str]: ...
    @property
    def class_names(self) -> list[str]: ...
    def labels(self) -> npt.NDArray[np.int32]:
        """class index per cell, (height, width): a read-only view (no copy)"""
    def layer(self, name: str) -> npt.NDArray[np.float32]:
        """one feature's values, (height, width): a read-only view"""
    def obstacles(self) -> npt.NDArray[np.uint8]:
        """1 where the cell is an obstacle, (height, width): a read-only view"""
    def seen(self) -> list[bool]:
        """per feature: whether it has a free cell with a value"""
    def world_to_cell(self, x: float, y: float) -> Optional[Tuple[int, int]]: ...
    def cell_to_world(self, col: int, row: int) -> Tuple[float, float]: ...

class Demonstration:
    """A driven path as 8-connected cells."""
    @property
    def name(self) -> str: ...
    @property
    def cells(self) -> list[int]:
        """linear cell indices (row * width + col)"""
    def __len__(self) -> int: ...

class Posterior:
    """RABRL's posterior over the reward space."""
    features: list[str]
    seen: list[bool]
    summed: list[bool]
    selected: list[float]
    map_vector: list[float]
    mean_vector: list[float]
    distinct_vectors: int
    solves: int
    sweeps: int
    tau_evaluations: int
    pruned_classes: int
    never_solved_classes: int
    seconds: float
    @property
    def values(self) -> npt.NDArray[np.float64]: ...
    @property
    def marginals(self) -> npt.NDArray[np.float64]:
        """(features, |W|)"""
    @property
    def entropies(self) -> npt.NDArray[np.float64]: ...
    @property
    def rules(self) -> list[str]: ...
    @property
    def tau(self) -> dict[str, Union[float, bool]]: ...
    @property
    def vectors(self) -> npt.NDArray[np.float64]: ...
    @property
    def log_prior(self) -> npt.NDArray[np.float64]: ...
    @property
    def log_likelihood(self) -> npt.NDArray[np.float64]: ...
    @property
    def log_posterior(self) -> npt.NDArray[np.float64]: ...
    @property
    def posterior(self) -> npt.NDArray[np.float64]: ...
    def report(self) -> str: ...
    def brief_report(self) -> str: ...

class MaxEntResult:
    """MaxEnt IRL's fit (the paper's baseline)."""
    weights: list[float]
    tau: float
    @property
    def iterations(self) -> int: ...
    @property
    def log_likelihood(self) -> float: ...
    @property
    def gradient_norm(self) -> float: ...
    @property
    def converged(self) -> bool: ...
    @property
    def termination(self) -> str: ...
    def report(self) -> str: ...

def read_map(path: str) -> FeatureMap: ...
def map_from_labels(labels: npt.ArrayLike, classes: Sequence[str],
                    obstacles: Sequence[str] = ..., resolution: float = 1.0,
                    origin: Tuple[float, float, float] = (0.0, 0.0, 0.0)) -> FeatureMap: ...
def map_from_layers(layers: npt.ArrayLike, names: Sequence[str],
                    obstacles: Optional[npt.ArrayLike] = None, resolution: float = 1.0,
                    origin: Tuple[float, float, float] = (0.0, 0.0, 0.0)) -> FeatureMap: ...
def read_demonstrations(path: str, map: FeatureMap) -> list[Demonstration]: ...
def demonstration(map: FeatureMap, name: str, points: npt.ArrayLike,
                  world: bool = True) -> Demonstration: ...
def demonstration_cells(map: FeatureMap, demonstration: Demonstration) -> npt.NDArray[np.int32]: ...
def learn(map: FeatureMap, demos: Sequence[Demonstration], method: str = "rabrl",
          prior: str = "uniform", alpha: Optional[Weights] = None,
          values: Sequence[float] = (-2, -1, 0, 1), likelihood: str = "maxent",
          beta: float = 0.3, epsilon: float = 0.01, gauge: str = "auto", tau_min: float = 1.0,
          tau_max: float = 64.0, tau: Optional[float] = None, max_vectors: float = 1e6,
          base_cost: float = 2.0, threads: int = 0,
          progress: Optional[Callable[[int, int], None]] = None, init: Optional[Weights] = None,
          l2: float = 0.0, iterations: int = 200,
          features: Optional[Sequence[str]] = None,
          sweep_order: str = "auto", max_orders: int = 3,
          corridor_stretch: float = 1.5) -> Union[Posterior, MaxEntResult]: ...
def costmap(map: FeatureMap, weights: Weights, base_cost: float = 2.0,
            uncertain: Sequence[str] = (), policy: str = "lowest",
            footprint_radius: float = 0.0) -> npt.NDArray[np.float64]: ...
def risk_costmap(map: FeatureMap, posterior: Posterior, risk: str = "cvar:0.9",
                 base_cost: float = 2.0) -> npt.NDArray[np.float64]: ...
def plan(map: FeatureMap, costs: npt.ArrayLike, start: Point, goal: Point,
         world: bool = True) -> dict: ...
def likelihood(map: FeatureMap, demos: Sequence[Demonstration], weights: Weights,
               tau: float = 1.0, base_cost: float = 2.0, beta: float = 1.0) -> dict: ...
def soft_values(map: FeatureMap, weights: Weights, goal: Point, tau: float = 1.0,
                base_cost: float = 2.0, world: bool = True) -> npt.NDArray[np.float64]: ...
def expected_visits(map: FeatureMap, weights: Weights, start: Point, goal: Point,
                    tau: float = 1.0, base_cost: float = 2.0,
                    world: bool = True) -> npt.NDArray[np.float64]: ...
def reproduce(world: str = "village", seed: int = 1, runs: int = 5, beta: float = 0.3,
              epsilon: float = 0.01, threads: int = 0) -> dict: ...
