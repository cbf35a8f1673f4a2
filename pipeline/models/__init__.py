"""Learned OKSM predictors: Pokenet, its GRU ablation and ScrewNet extended to K joints, with
their targets, losses, training and prediction."""
