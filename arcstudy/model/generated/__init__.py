"""The generated model modules (``arcstudy.model.codegen``): do not edit, regenerate with
``python -m arcstudy.model.codegen``."""
