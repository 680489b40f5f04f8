"""turnstyle: shape analysis of scanned meshes, from Python.

Meshes are NumPy arrays (V float64 (n, 3), F int32 (m, 3)) or files; results are arrays or the
dictionaries the `turnstyle` CLI prints with --json. Every failure raises turnstyle.Error with
the library's .code and .message. Long calls release the GIL.

    import turnstyle
    V, F = turnstyle.read_mesh("piece.glb")
    values, vectors = turnstyle.laplace_eigenpairs(V, F, k=50)
    print(turnstyle.classify(["piece.glb"], model="chess.model")["results"][0]["function"])
"""
from turnstyle._turnstyle import (  # noqa: F401
    Error,
    Library,
    __version__,
    adf_signature,
    auto_diffusion,
    classify,
    cotan_laplacian,
    decode_mesh,
    descriptors,
    feature_options,
    features,
    file_features,
    heat_kernel_signature,
    laplace_eigenpairs,
    mass_matrix,
    options_key,
    outline,
    prepare,
    read_manifest,
    read_mesh,
    reeb_graph,
    repair,
    replace,
    sha256_file,
    shape_dna,
    skeleton,
    sort,
    synthetic,
    train,
    validate,
)

__all__ = [
    "Error", "Library", "__version__", "adf_signature", "auto_diffusion", "classify", "cotan_laplacian", "decode_mesh",
    "descriptors", "feature_options", "features", "file_features", "heat_kernel_signature",
    "laplace_eigenpairs", "mass_matrix", "options_key", "outline", "prepare", "read_manifest", "read_mesh", "reeb_graph", "repair",
    "replace", "sha256_file", "shape_dna", "skeleton", "sort", "synthetic", "train", "validate",
]
