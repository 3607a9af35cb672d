Header header
continuum_navigation/MovingObstacle[] obstacles
