"""The hydra configs of the recipes, shipped inside the package (``pkg://dlam.configs``).

One group per concern (``model/``, ``model_size/``, ``data/``, ``env/``, ``trainer/``, ``optim/``,
``policy/``, ``logger/``, ``benchmark/``) and one primary config per recipe. The checkout's
top-level ``configs`` is a link to this folder.
"""
