"""The dashboard served by the teacher: read models, task pictures, live events, pages."""
