def dump(*a, **k): raise NotImplementedError
def dumps(*a, **k): raise NotImplementedError
