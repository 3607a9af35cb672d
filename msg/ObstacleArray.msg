Header header
continuum_navigation/Obstacle[] obstacles
