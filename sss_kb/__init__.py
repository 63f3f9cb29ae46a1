"""SSS knowledge base: maps semantic models to RDF, stores them in Oxigraph, reasons and serves."""

__version__ = "0.2.0"
