"""Point-cloud extractors (numpy and numba, no RDF): read, preprocess, classify, segment into a SemanticModel.

- :mod:`extractors.io`: readers and writers, one module per format;
- :mod:`extractors.params`: the parameters of every stage and the profiles (no numba);
- :mod:`extractors.pipeline`: the stage registry and the pipeline documents;
- :mod:`extractors.extract`: :func:`~extractors.extract.extract`, which runs the stages and builds the model;
- :mod:`extractors.model`: the :class:`~extractors.model.SemanticModel` handed to the knowledge base;
- :mod:`extractors.synthetic`: a synthetic disaster scene and its simulated scan;
- :mod:`extractors.evaluation`: accuracy against ground truth, and figures.
"""

import os as _os

# numba tries TBB first, and warns on every run when the installed TBB is too old for it; OpenMP and
# numba's own work queue need nothing more
_os.environ.setdefault("NUMBA_THREADING_LAYER_PRIORITY", "omp workqueue tbb")
