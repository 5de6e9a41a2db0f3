"""HTML pages (Jinja2, templates in the top-level ``templates/``) and their figures."""
