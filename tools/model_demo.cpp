// Placeholder so the tree configures; replaced below.
int main() { return 0; }
