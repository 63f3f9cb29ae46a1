"""The errors a knowledge base raises: each is a ValueError whose message says what to do."""


class KnowledgeBaseError(ValueError):
    """A request the knowledge base refuses; the message says why."""


class LoadError(KnowledgeBaseError):
    """A file that cannot be loaded; nothing of it was added."""


class QueryError(KnowledgeBaseError):
    """A SPARQL query or update that does not parse or cannot run."""
