"""The paper's models as Pyomo AbstractModels, one per file (installed as ``cppmodel.models``)."""
