"""The state store's fingerprints are stable: across pickling and processes."""

import os
import pickle
import subprocess
import sys

from analysis.store import canonical_text, fingerprint
from models.classic import philosophers, simple_protocol


def test_fingerprint_survives_pickling():
    for net in (philosophers.coloured(3), simple_protocol.net()):
        for _, s in net.successors(net.initial_state):
            copy = pickle.loads(pickle.dumps(s))
            assert copy == s
            assert canonical_text(copy) == canonical_text(s)
            assert fingerprint(copy) == fingerprint(s)


def test_fingerprint_is_independent_of_the_hash_seed():
    code = (
        "from analysis.store import fingerprint; from models.classic import simple_protocol; "
        "n = simple_protocol.net(); print(fingerprint(n.successors(n.initial_state)[0][1]).hex())"
    )
    outs = set()
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        outs.add(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                check=True).stdout.strip())
    assert len(outs) == 1


def test_different_states_differ():
    net = philosophers.coloured(3)
    states = {s for _, s in net.successors(net.initial_state)}
    assert len({fingerprint(s) for s in states}) == len(states)
