"""Suite-wide test settings."""

from hypothesis import settings

# The first call of a jitted function compiles it, which can take longer than
# hypothesis' default 200 ms deadline on a loaded machine; a deadline there only
# measures numba. Tests that guard against hangs set their own deadline explicitly.
settings.register_profile("ipu", deadline=None)
settings.load_profile("ipu")
