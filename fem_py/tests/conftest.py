import logging

# the JIT (cffi/setuptools) logs every compilation at INFO on the root logger
logging.getLogger().setLevel(logging.WARNING)

SOLVENT = dict(c0=1.0, alpha=4.0, c_bar=0.2, gamma=5e-4, mobility=1e5, n_mono=1.0)


def solvent(dynamics):
    if dynamics is None:
        return None
    return dict(SOLVENT, dynamics=dynamics)


LAWS = ["neo-hooke", "gent"]
KINEMATICS = ["plane-stress", "plane-strain"]
DYNAMICS = [None, "cahn-hilliard", "allen-cahn"]
VARIANTS = [(l, k, d) for l in LAWS for k in KINEMATICS for d in DYNAMICS]


def variant_id(v):
    l, k, d = v
    return f"{l}-{k}-{d or 'elastic'}"
