"""Small models whose tokens lose their types when pickled (index values in an alias or a list, records): the processes backend must give them back (analysis.explore.partitioned.value_retyper)."""
import cpn
from cpn import colours, var, ms, empty


def records(n: int = 4):
    """Record tokens read through field access (r.x) after travelling between partitions."""
    X = colours.index("X", 1, n, label="x")
    R = colours.record("R", x=X, c=colours.integer("C", 0, 3))
    r = var("r", R)
    top = cpn.Module("Top")
    p = top.place("P", R, init=[R(x=X(1), c=0), R(x=X(2), c=1)])
    q = top.place("Q", R)
    t = top.transition("Step")
    top.arc(p, t, r)
    top.arc(t, q, lambda r, R=R, X=X: ms(R(x=X.succ(r.x), c=(r.c + 1) % 4)))
    u = top.transition("Back")
    top.arc(q, u, r)
    top.arc(u, p, lambda r: ms(r.replace(c=(r.c + 1) % 4)))
    return cpn.Net(top, name="records")


def mixed_numbers():
    """A REAL place holding 1 or 1.0 / 2 or 2.0 depending on the path (equal values, different types)."""
    REAL = colours.real("REAL")
    I = colours.integer("I", 0, 3)
    x, k = var("x", REAL), var("k", I)
    top = cpn.Module("Top")
    a = top.place("A", REAL, init=[1])
    cnt = top.place("K", I, init=[0])
    t1 = top.transition("Half", guard=lambda k: k < 3)
    top.arc(a, t1, x)
    top.arc(t1, a, lambda x: ms(x * 2 / 2))          # float 1.0 for int 1
    top.arc(cnt, t1, k)
    top.arc(t1, cnt, lambda k: k + 1)
    t2 = top.transition("Int", guard=lambda k: k < 3)
    top.arc(a, t2, x)
    top.arc(t2, a, lambda x: ms(int(x) % 2 + 1))      # int
    top.arc(cnt, t2, k)
    top.arc(t2, cnt, lambda k: k + 1)
    return cpn.Net(top, name="mixed")


def timed_float(steps: int = 6):
    """Timed net with fractional delays: model time is a non-integer float."""
    T = colours.integer("T", 0, 100, timed=True)
    n = var("n", T)
    top = cpn.Module("Top")
    a = top.place("A", T, init=[0, 1])
    b = top.place("B", T)
    t = top.transition("Go", delay=2.5, guard=lambda n: n < steps)
    top.arc(a, t, n)
    top.arc(t, b, lambda n: ms(n + 1))
    u = top.transition("Ret", delay=lambda n: 0.25 * (n % 3))
    top.arc(b, u, n)
    top.arc(u, a, n)
    return cpn.Net(top, name="timed_float")


def index_text(kind: str = "alias", n: int = 3):
    """Index values whose text (ph(1) vs 1) goes into a STRING token.  The tokens travel
    between partitions in places whose colour set is not retyped on decode (an alias of an
    index colour set, or a list of index values)."""
    PH = colours.index("PH", 1, n, label="ph")
    STR = colours.string("STR")
    top = cpn.Module("Top")
    if kind == "alias":
        A = colours.alias("PH2", PH)
        p = var("p", A)
        a = top.place("A", A, init=[PH(1)])
        first = lambda p: p
        step = lambda p, PH=PH: ms(PH.succ(p))
    else:
        A = colours.list_of("PHS", PH, 1, 1)
        p = var("p", A)
        a = top.place("A", A, init=[(PH(1),)])
        first = lambda p: p[0]
        step = lambda p, PH=PH: ms((PH.succ(p[0]),))
    log = top.place("Log", STR, init=[""])
    s = var("s", STR)
    t = top.transition("Step", guard=lambda s: len(s) < 12)
    top.arc(a, t, p)
    top.arc(t, a, step)
    top.arc(log, t, s)
    top.arc(t, log, lambda s, p, first=first: s + str(first(p))[-3:-1] if str(first(p)).startswith("ph") else s + "#" + str(first(p)))
    return cpn.Net(top, name=f"index_text_{kind}")
