"""CPN models: the robot controller and the classic reference nets.

* :mod:`models.controller`: the open-architecture robot controller as a hierarchical timed CPN
  whose guards and code segments run :mod:`robot` code (``docs/controller.md``);
* :mod:`models.classic`: the CPN Tools sample nets and the CPN book's protocols, checked against
  their published state-space figures.

A model is built by a function whose parameters are keywords with defaults (``net`` in most
modules), so the command line takes it as ``cpn report models.classic.simple_protocol:net``.  The subpackages are imported on demand
(``import models.controller``), not by ``import models``.
"""
