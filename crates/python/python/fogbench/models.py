"""fogbench's models behind one ``predict``: any registry spec the CLI takes (``sgm``,
``sgm:paths=4``, ``cfdnet:WEIGHTS.cfd``, ``raft-stereo:raftstereo-sceneflow.pth``,
``ffa:W+sgm``, ``preds:DIR``, ``cmd:…``). :func:`names` lists them.

>>> m = fogbench.models.load("sgm:disp=128")
>>> disp = m.predict(left, right)        # H×W float32, NaN where the model gives none
"""

from ._fogbench import Model, load, names

__all__ = ["load", "Model", "names"]
