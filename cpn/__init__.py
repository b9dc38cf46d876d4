"""cpn: hierarchical timed Coloured Petri Nets in Python.

Build a model from :class:`Module` s (places, transitions, arcs with Python
inscriptions, substitution transitions, fusion sets), compile it into a
:class:`Net`, then simulate it (:mod:`cpn.simulator`) or explore its state
space (:mod:`analysis`).

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 2)
>>> top = cpn.Module("Top")
>>> a = top.place("A", PH, init=PH.all())
>>> b = top.place("B", PH)
>>> t = top.transition("Move")
>>> p = cpn.var("p", PH)
>>> _ = top.arc(a, t, p); _ = top.arc(t, b, p)
>>> net = cpn.Net(top)
>>> len(net.successors(net.initial_state))
2
"""

from . import colours
from .colours import BOOL, INT, REAL, STRING, UNIT, ColourSet
from .errors import (
    ColourError,
    CPNError,
    HierarchyError,
    InscriptionError,
    ModelError,
    MultiSetError,
    NotEnabledError,
    UnknownElementError,
)
from .inscriptions import P_HIGH, P_LOW, P_NORMAL, Const, Copies, Sum, Tuple, Var, var
from .module import Arc, Module, Place, Substitution, Transition
from .multiset import MultiSet, TimedMultiSet, empty, ms
from .net import Net
from .state import BindingElement, PlaceInstance, State, TransitionInstance
from .simulator import RunResult, SimulationError, Simulator
from .system import TransitionSystem
from . import encoding, monitors
from .cpntools import load as load_cpn
from .cpntools import save as save_cpn

#: the version of the ``cpn`` distribution
__version__ = "0.1.0"

__all__ = [
    "colours",
    "ColourSet",
    "UNIT",
    "BOOL",
    "INT",
    "REAL",
    "STRING",
    "CPNError",
    "ColourError",
    "MultiSetError",
    "ModelError",
    "InscriptionError",
    "HierarchyError",
    "NotEnabledError",
    "UnknownElementError",
    "Var",
    "Const",
    "Tuple",
    "Sum",
    "Copies",
    "var",
    "P_HIGH",
    "P_NORMAL",
    "P_LOW",
    "Module",
    "Place",
    "Transition",
    "Arc",
    "Substitution",
    "MultiSet",
    "TimedMultiSet",
    "ms",
    "empty",
    "Net",
    "TransitionSystem",
    "encoding",
    "State",
    "BindingElement",
    "PlaceInstance",
    "TransitionInstance",
    "Simulator",
    "RunResult",
    "SimulationError",
    "monitors",
    "load_cpn",
    "save_cpn",
    "__version__",
]
