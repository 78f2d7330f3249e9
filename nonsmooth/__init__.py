"""Non-smooth fixed-order refinement (Apkarian–Noll style)."""
