"""The classic reference nets, one module each, most translated from CPN Tools sample files or the
CPN book (Jensen & Kristensen, *Coloured Petri Nets*, 2009) with the source named in the module.

Each module's ``net(...)`` builds its net (:mod:`.philosophers` has ``pt`` and ``coloured``); the tests check the state spaces against CPN Tools'
published figures.

>>> from models.classic import simple_protocol
>>> simple_protocol.net().name
'SimpleProtocol'
"""
