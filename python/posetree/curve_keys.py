"""CURVE key files as `posetree keygen` writes them (and czmq's certificates): Z85 text lines
`public-key = "..."` and, in a key pair, `secret-key = "..."`; '#' starts a comment."""
import re

_LINE = re.compile(r'^\s*(public-key|secret-key)\s*=\s*"?([^"\s]*)"?\s*$')
_Z85 = re.compile(r"^[0-9a-zA-Z.\-:+=^!/*?&<>()\[\]{}@%$#]{40}$")


def read_key_file(path, need_secret=False):
    """(public, secret) Z85 keys of a key file (secret None in a public-key file); raises
    ValueError naming the file and line."""
    keys = {}
    with open(path, encoding="ascii") as f:
        for number, line in enumerate(f, 1):
            m = _LINE.match(line)
            if not m:
                continue
            if not _Z85.match(m.group(2)):
                raise ValueError("%s:%d: %s is not a 40-character Z85 key" %
                                 (path, number, m.group(1)))
            keys[m.group(1)] = m.group(2)
    if "public-key" not in keys:
        raise ValueError("%s: no public-key line (posetree keygen writes key files)" % path)
    if need_secret and "secret-key" not in keys:
        raise ValueError("%s: no secret-key line: this is a public-key file, a key pair is "
                         "needed" % path)
    return keys["public-key"], keys.get("secret-key")
