"""The learned OKSM predictors: Pokenet, its GRU ablation and ScrewNet extended to K joints, their
inputs and targets, losses, batch augmentations and prediction."""
