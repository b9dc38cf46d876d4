"""Telephones, the CPN Tools sample net (fusion sets).

Source: ``cpntools-samples/Telephones/Telephones.cpn``.  Pages: ``Phone`` (top;
substitution transitions ``BreakSen``, ``BreakRec``, ``EstabCon``),
``BreakSen``, ``BreakRec``, ``EstabCon`` (substitution transitions
``BreakEng`` and ``Dialing``), ``BreakEng``, ``Dialing``.  The place
``Engaged`` of ``BreakSen``, ``BreakRec``, ``EstabCon``, ``BreakEng`` and
``Dialing`` is one place: fusion set ``FG:Engaged``.  CPN ML declarations::

    colset U = index u with 1..10;
    colset UxU = product U * U;
    var x, y : U;

Port/socket assignment: ``Inactive``, ``Connected`` and ``Connection`` of
``BreakSen``, ``BreakRec`` and ``EstabCon`` are assigned to the places of the
same name on ``Phone``; ``Inactive``, ``NoTone`` and ``Request`` of
``BreakEng`` and ``Dialing`` to those of ``EstabCon``.

==========================  ==================================================
Dialing'LiftInac            ``Inactive x`` -> ``Continuous x``, ``Engaged x``
Dialing'RepCont             ``Continuous x``, ``Engaged x`` -> ``Inactive x``
Dialing'Dial                ``Continuous x`` -> ``NoTone x``, ``Request (x,y)``
                            (``y`` free: every number may be dialled)
BreakEng'Engaged            ``NoTone x``, ``Request (x,y)``, ``Engaged y``
                            (double arc) -> ``Short x``
BreakEng'RepShort           ``Short x``, ``Engaged x`` -> ``Inactive x``
EstabCon'Free               ``NoTone x``, ``Request (x,y)``, ``Inactive y`` ->
                            ``Long x``, ``Ringing y``, ``Call (x,y)``,
                            ``Engaged y``
EstabCon'LiftRinging        ``Long x``, ``Ringing y``, ``Call (x,y)`` ->
                            ``Connected x``, ``Connected y``,
                            ``Connection (x,y)``
EstabCon'RepLong            ``Long x``, ``Ringing y``, ``Call (x,y)``,
                            ``Engaged 1`x++1`y`` -> ``Inactive x``,
                            ``Inactive y``
EstabCon'RepNoTone          ``NoTone x``, ``Request (x,y)``, ``Engaged x`` ->
                            ``Inactive x``
BreakSen'RepConSen          ``Connected x``, ``Connected y``,
                            ``Connection (x,y)``, ``Engaged x`` ->
                            ``Disconnected y``, ``Inactive x``
BreakSen'RepDisc            ``Disconnected y``, ``Engaged y`` -> ``Inactive y``
BreakRec'LiftRepl           ``Replaced y`` -> ``Connected y``
BreakRec'RepConR            ``Connected y``, ``Connection (x,y)`` (double
                            arc) -> ``Replaced y``
BreakRec'RepRepl            ``Replaced y``, ``Engaged 1`x++1`y``,
                            ``Connected x``, ``Connection (x,y)`` ->
                            ``Inactive x``, ``Inactive y``
==========================  ==================================================

Deviations: ``users`` (the size of ``U``) is a parameter, default 10 as in
CPN Tools.  CPN Tools ignores the inscriptions written on the arcs between
``Phone``'s places and its substitution transitions; so do we (they are not
translated).  The initial markings written on port places (``U.all()`` on the
``Inactive`` ports) are those of their socket ``Phone'Inactive``, as in CPN
Tools.  The fusion place is reported under its first member,
``BreakSen'Engaged 1``.

>>> net = net(users=3)
>>> net.place("Dialing'Engaged 1").name, len(net.place("Engaged").members)
("BreakSen'Engaged 1", 5)
>>> for be, _ in net.successors(net.initial_state): print(net.format_binding(be))
(Dialing'LiftInac 1, <x=u(1)>)
(Dialing'LiftInac 1, <x=u(2)>)
(Dialing'LiftInac 1, <x=u(3)>)
"""

from __future__ import annotations

import cpn
from cpn import colours, var

__all__ = ["FUSION", "net"]

#: The name of the fusion set of the ``Engaged`` places.
FUSION = "FG:Engaged"


def net(users: int = 10) -> cpn.Net:
    """The telephone system of CPN Tools with ``users`` telephones (CPN Tools: 10)."""
    # Long by design: a net's description: one place, transition or arc per line.
    if not isinstance(users, int) or users < 1:
        raise ValueError(f"net(users=...): at least one telephone, got {users!r}")
    U = colours.index("U", 1, users, label="u")
    UxU = colours.product("UxU", U, U)
    x, y = var("x", U), var("y", U)
    xy = (x, y)

    # -- page BreakSen --------------------------------------------------------
    bs = cpn.Module("BreakSen")
    bs_disconnected = bs.place("Disconnected", U)
    bs_engaged = bs.place("Engaged", U, fusion=FUSION)
    bs_connection = bs.place("Connection", UxU, port="in")
    bs_inactive = bs.place("Inactive", U, port="out")
    bs_connected = bs.place("Connected", U, port="in")
    rep_con_sen = bs.transition("RepConSen")
    rep_disc = bs.transition("RepDisc")
    bs.arc(rep_con_sen, bs_disconnected, y)
    bs.arc(bs_disconnected, rep_disc, y)
    bs.arc(bs_connected, rep_con_sen, x)
    bs.arc(bs_connected, rep_con_sen, y)
    bs.arc(rep_con_sen, bs_inactive, x)
    bs.arc(rep_disc, bs_inactive, y)
    bs.arc(bs_connection, rep_con_sen, xy)
    bs.arc(bs_engaged, rep_con_sen, x)
    bs.arc(bs_engaged, rep_disc, y)

    # -- page BreakRec --------------------------------------------------------
    br = cpn.Module("BreakRec")
    br_replaced = br.place("Replaced", U)
    br_engaged = br.place("Engaged", U, fusion=FUSION)
    br_connection = br.place("Connection", UxU, port="in")
    br_inactive = br.place("Inactive", U, port="out")
    br_connected = br.place("Connected", U, port="in")
    lift_repl = br.transition("LiftRepl")
    rep_con_r = br.transition("RepConR")
    rep_repl = br.transition("RepRepl")
    br.arc(br_replaced, lift_repl, y)
    br.arc(rep_con_r, br_replaced, y)
    br.arc(br_replaced, rep_repl, y)
    br.arc(br_engaged, rep_repl, x + y)
    br.arc(lift_repl, br_connected, y)
    br.arc(br_connected, rep_con_r, y)
    br.arc(br_connected, rep_repl, x)
    br.arc(br_connection, rep_repl, xy)
    br.arc(br_connection, rep_con_r, xy, both=True)
    br.arc(rep_repl, br_inactive, y)
    br.arc(rep_repl, br_inactive, x)

    # -- page BreakEng --------------------------------------------------------
    be = cpn.Module("BreakEng")
    be_short = be.place("Short", U)
    be_engaged = be.place("Engaged", U, fusion=FUSION)
    be_request = be.place("Request", UxU, port="in")
    be_inactive = be.place("Inactive", U, port="out")
    be_notone = be.place("NoTone", U, port="in")
    engaged_t = be.transition("Engaged")
    rep_short = be.transition("RepShort")
    be.arc(engaged_t, be_short, x)
    be.arc(be_short, rep_short, x)
    be.arc(be_notone, engaged_t, x)
    be.arc(rep_short, be_inactive, x)
    be.arc(be_request, engaged_t, xy)
    be.arc(be_engaged, engaged_t, y, both=True)
    be.arc(be_engaged, rep_short, x)

    # -- page Dialing ---------------------------------------------------------
    dl = cpn.Module("Dialing", declarations=[y])
    dl_continuous = dl.place("Continuous", U)
    dl_engaged = dl.place("Engaged", U, fusion=FUSION)
    dl_request = dl.place("Request", UxU, port="out")
    dl_inactive = dl.place("Inactive", U, port="in")
    dl_notone = dl.place("NoTone", U, port="out")
    lift_inac = dl.transition("LiftInac")
    rep_cont = dl.transition("RepCont")
    dial = dl.transition("Dial")
    dl.arc(lift_inac, dl_continuous, x)
    dl.arc(dl_continuous, rep_cont, x)
    dl.arc(dl_continuous, dial, x)
    dl.arc(dial, dl_notone, x)
    dl.arc(dl_inactive, lift_inac, x)
    dl.arc(rep_cont, dl_inactive, x)
    dl.arc(dial, dl_request, xy)
    dl.arc(lift_inac, dl_engaged, x)
    dl.arc(dl_engaged, rep_cont, x)

    # -- page EstabCon --------------------------------------------------------
    ec = cpn.Module("EstabCon")
    ec_notone = ec.place("NoTone", U)
    ec_long = ec.place("Long", U)
    ec_ringing = ec.place("Ringing", U)
    ec_request = ec.place("Request", UxU)
    ec_call = ec.place("Call", UxU)
    ec_engaged = ec.place("Engaged", U, fusion=FUSION)
    ec_connection = ec.place("Connection", UxU, port="out")
    ec_connected = ec.place("Connected", U, port="out")
    ec_inactive = ec.place("Inactive", U, port="io")
    free = ec.transition("Free")
    lift_ringing = ec.transition("LiftRinging")
    rep_long = ec.transition("RepLong")
    ec.substitute("BreakEng", be, {"Inactive": ec_inactive, "NoTone": ec_notone, "Request": ec_request})
    ec.substitute("Dialing", dl, {"Inactive": ec_inactive, "NoTone": ec_notone, "Request": ec_request})
    rep_no_tone = ec.transition("RepNoTone")
    ec.arc(free, ec_long, x)
    ec.arc(ec_notone, free, x)
    ec.arc(ec_long, lift_ringing, x)
    ec.arc(free, ec_ringing, y)
    ec.arc(ec_ringing, lift_ringing, y)
    ec.arc(ec_long, rep_long, x)
    ec.arc(ec_ringing, rep_long, y)
    ec.arc(ec_notone, rep_no_tone, x)
    ec.arc(ec_request, free, xy)
    ec.arc(ec_request, rep_no_tone, xy)
    ec.arc(free, ec_call, xy)
    ec.arc(ec_call, lift_ringing, xy)
    ec.arc(ec_call, rep_long, xy)
    ec.arc(ec_engaged, rep_no_tone, x)
    ec.arc(ec_engaged, rep_long, x + y)
    ec.arc(free, ec_engaged, y)
    ec.arc(ec_inactive, free, y)
    ec.arc(lift_ringing, ec_connected, x)
    ec.arc(lift_ringing, ec_connected, y)
    ec.arc(rep_long, ec_inactive, x)
    ec.arc(rep_long, ec_inactive, y)
    ec.arc(rep_no_tone, ec_inactive, x)
    ec.arc(lift_ringing, ec_connection, xy)

    # -- page Phone (top) ---------------------------------------------------------
    top = cpn.Module("Phone")
    inactive = top.place("Inactive", U, init=U.all())
    connected = top.place("Connected", U)
    connection = top.place("Connection", UxU)
    top.substitute("BreakSen", bs, {"Connected": connected, "Inactive": inactive, "Connection": connection})
    top.substitute("BreakRec", br, {"Connection": connection, "Inactive": inactive, "Connected": connected})
    top.substitute("EstabCon", ec, {"Inactive": inactive, "Connected": connected, "Connection": connection})
    return cpn.Net(top, name="Telephones")
