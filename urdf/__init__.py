"""The platforms' and the lab's description files, installed as the package data ``rss_pin.urdf``
(``[tool.setuptools] package-dir`` maps this folder there): found at run time through
``importlib.resources``, so a wheel and a checkout read the same files."""
