"""The lazy public faces (pipeline.lazy) give every listed name from its module (issue 18).

pipeline.turbojet stays an eager package: its function ``simulate`` shares the name of its
module ``simulate``, and importing that module (as the test cell does) would rebind the
package's attribute to the module behind a lazy face's back.
"""

from __future__ import annotations

import importlib

import pytest

LAZY_PACKAGES = ("pipeline.sweep", "pipeline.atmosphere")


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_every_public_name_resolves_to_its_home(package):
    module = importlib.import_module(package)
    homes = module._HOMES
    assert module.__all__ == sorted(homes)
    for name, home in homes.items():
        assert getattr(module, name) is getattr(importlib.import_module(home), name), name
    assert set(module.__all__) <= set(dir(module))
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018
