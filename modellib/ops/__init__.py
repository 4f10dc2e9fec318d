"""Pure mesh kernels: CSR arrays in, CSR arrays and index maps out.

One tool per module: `select`, `extrude`, `subdivide`, `shape`. None of them
knows about `Model` or selections; the model calls them and carries its labels
across with the index maps they return.
"""
