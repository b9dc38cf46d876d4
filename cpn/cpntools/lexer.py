"""Tokens of CPN ML (Standard ML with CPN Tools' multiset and time operators).

>>> [(t.kind, t.text) for t in tokenize('1`(n,"a")++ ~2 @+ Wait (* c *)')]
[('int', '1'), ('sym', '`'), ('(', '('), ('id', 'n'), (',', ','), ('string', '"a"'), (')', ')'), ('sym', '++'), ('int', '~2'), ('sym', '@+'), ('id', 'Wait'), ('eof', '')]
>>> tokenize('#re p')[0].kind, tokenize('#"x"')[0].value
('select', 'x')
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .errors import MLError

__all__ = ["Token", "tokenize", "KEYWORDS"]

KEYWORDS = frozenset(
    "abstype and andalso as case datatype do else end exception fn fun handle if in infix infixr "
    "let local nonfix of op open orelse raise rec then type val with withtype while".split()
)
# reserved symbolic words (punctuation of the grammar, not identifiers)
RESERVED_SYMBOLS = frozenset([":", "|", "=>", "->", ":>", "="])
SYMBOL_CHARS = set("!%&$#+-/:<=>?@\\~`^|*")
PUNCT = set("()[]{},;")


@dataclass(frozen=True)
class Token:
    kind: str  # int real string char id sym select punct-char keyword eof ...
    text: str
    value: Any
    pos: int
    end: int

    def __repr__(self) -> str:
        return f"Token({self.kind!r}, {self.text!r}@{self.pos})"


def _string(src: str, i: int) -> tuple[str, int]:
    """Read an ML string literal starting at the quote at *i*; return (value, end)."""
    out = []
    j = i + 1
    n = len(src)
    while j < n:
        c = src[j]
        if c == '"':
            return "".join(out), j + 1
        if c == "\\":
            j += 1
            if j >= n:
                break
            e = src[j]
            simple = {"n": "\n", "t": "\t", '"': '"', "\\": "\\", "a": "\a", "b": "\b", "v": "\v", "f": "\f", "r": "\r"}
            if e in simple:
                out.append(simple[e])
                j += 1
            elif e.isdigit() and src[j:j + 3].isdigit():
                out.append(chr(int(src[j:j + 3])))
                j += 3
            elif e == "^" and j + 1 < n:
                out.append(chr(ord(src[j + 1]) - 64))
                j += 2
            elif e.isspace():  # \  ... \ gap
                k = j
                while k < n and src[k].isspace():
                    k += 1
                if k < n and src[k] == "\\":
                    j = k + 1
                else:
                    raise MLError("bad string gap", text=src, pos=j)
            elif e == "u" and src[j + 1:j + 5].isalnum():
                out.append(chr(int(src[j + 1:j + 5], 16)))
                j += 5
            else:
                raise MLError(f"unknown escape \\{e} in a string", text=src, pos=j - 1)
            continue
        if c == "\n":
            raise MLError("a string literal runs past the end of the line", text=src, pos=i)
        out.append(c)
        j += 1
    raise MLError("unterminated string literal", text=src, pos=i)


def tokenize(src: str) -> list[Token]:
    """The tokens of *src*, comments dropped, ending with an ``eof`` token."""
    # Long by design: one scanner loop, one branch per CPN ML token class.
    toks: list[Token] = []
    i, n = 0, len(src)
    while i < n:
        c = src[i]
        if c.isspace():
            i += 1
            continue
        if src.startswith("(*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if src.startswith("(*", j):
                    depth += 1
                    j += 2
                elif src.startswith("*)", j):
                    depth -= 1
                    j += 2
                else:
                    j += 1
            if depth:
                raise MLError("unterminated comment (* ... *)", text=src, pos=i)
            i = j
            continue
        start = i
        if c.isdigit() or (c == "~" and i + 1 < n and src[i + 1].isdigit()):
            j = i + 1 if c == "~" else i
            if src.startswith("0x", j) or src.startswith("0X", j):
                k = j + 2
                while k < n and src[k] in "0123456789abcdefABCDEF":
                    k += 1
                v = int(src[j + 2:k], 16)
                toks.append(Token("int", src[start:k], -v if c == "~" else v, start, k))
                i = k
                continue
            k = j
            while k < n and src[k].isdigit():
                k += 1
            real = False
            if k + 1 < n and src[k] == "." and src[k + 1].isdigit():
                real = True
                k += 1
                while k < n and src[k].isdigit():
                    k += 1
            if k < n and src[k] in "eE" and (k + 1 < n and (src[k + 1].isdigit() or src[k + 1] == "~" and k + 2 < n and src[k + 2].isdigit())):
                real = True
                k += 2
                while k < n and src[k].isdigit():
                    k += 1
            text = src[start:k]
            num = text.replace("~", "-")
            toks.append(Token("real" if real else "int", text, float(num) if real else int(num), start, k))
            i = k
            continue
        if c == '"':
            v, k = _string(src, i)
            toks.append(Token("string", src[start:k], v, start, k))
            i = k
            continue
        if c == "#" and i + 1 < n and src[i + 1] == '"':
            v, k = _string(src, i + 1)
            if len(v) != 1:
                raise MLError(f"a character literal holds one character, got {v!r}", text=src, pos=i)
            toks.append(Token("char", src[start:k], v, start, k))
            i = k
            continue
        if c == "#" and i + 1 < n and (src[i + 1].isalnum() or src[i + 1] == "_"):
            k = i + 1
            while k < n and (src[k].isalnum() or src[k] in "_'"):
                k += 1
            label = src[i + 1:k]
            toks.append(Token("select", src[start:k], label, start, k))
            i = k
            continue
        if c.isalpha() or c == "'" or (c == "_" and i + 1 < n and (src[i + 1].isalnum() or src[i + 1] in "_'")):
            k = i
            while k < n and (src[k].isalnum() or src[k] in "_'"):
                k += 1
            # long identifiers: Structure.member (the member may be symbolic)
            while k + 1 < n and src[k] == ".":
                if src[k + 1].isalpha():
                    k += 1
                    while k < n and (src[k].isalnum() or src[k] in "_'"):
                        k += 1
                elif src[k + 1] in SYMBOL_CHARS:
                    k += 1
                    while k < n and src[k] in SYMBOL_CHARS:
                        k += 1
                    break
                else:
                    break
            text = src[start:k]
            if text in KEYWORDS:
                toks.append(Token(text, text, text, start, k))
            else:
                toks.append(Token("id", text, text, start, k))
            i = k
            continue
        if c == "_":
            toks.append(Token("_", "_", "_", start, i + 1))
            i += 1
            continue
        if src.startswith("...", i):
            toks.append(Token("...", "...", "...", start, i + 3))
            i += 3
            continue
        if c in PUNCT:
            toks.append(Token(c, c, c, start, i + 1))
            i += 1
            continue
        if c in SYMBOL_CHARS:
            k = i
            while k < n and src[k] in SYMBOL_CHARS:
                k += 1
            text = src[start:k]
            kind = text if text in RESERVED_SYMBOLS else "sym"
            toks.append(Token(kind, text, text, start, k))
            i = k
            continue
        if c == ".":
            raise MLError("unexpected '.'", text=src, pos=i)
        raise MLError(f"unexpected character {c!r}", text=src, pos=i)
    toks.append(Token("eof", "", None, n, n))
    return toks
